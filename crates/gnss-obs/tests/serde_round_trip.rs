//! The `serde` feature: satellite ids as their RINEX names, observation epochs through JSON and back
//! (run with `cargo test -p gnss-obs --features serde`).
#![cfg(feature = "serde")]

use gnss_obs::tdcp::{ObsEpoch, SatObs};
use gnss_obs::{GnssSystem, SvId};
use ins_core::GpsTime;
use nalgebra::Vector3;
use proptest::prelude::*;

#[test]
fn satellite_ids_are_rinex_names() {
    let sv = SvId::new(GnssSystem::Galileo, 5).unwrap();
    assert_eq!(serde_json::to_string(&sv).unwrap(), r#""E05""#);
    assert_eq!(serde_json::from_str::<SvId>(r#""E05""#).unwrap(), sv);
    assert_eq!(serde_json::from_str::<SvId>(r#""G 7""#).unwrap(), SvId::gps(7).unwrap());
    for bad in [r#""G00""#, r#""X05""#, r#""G100""#, "5", r#""""#] {
        assert!(serde_json::from_str::<SvId>(bad).is_err(), "{bad} was accepted");
    }
    assert_eq!(serde_json::to_string(&GnssSystem::BeiDou).unwrap(), r#""beidou""#);
}

#[test]
fn observation_epoch_round_trips() {
    let sat = |sv: SvId, phase: f64| SatObs {
        sv,
        phase_cycles: phase,
        phase_sigma_cycles: 0.01,
        wavelength_m: 0.190_293_672_798_365,
        cn0_dbhz: 45.5,
        lock_time_s: 123.4,
        sat_pos_e_m: Vector3::new(15_600_000.0, 7_540_000.0, 20_140_000.0),
        sat_vel_e_mps: Vector3::new(-1_200.5, 2_500.25, 300.0),
        sat_clock_s: 1.25e-4,
    };
    let epoch = ObsEpoch {
        time: GpsTime::from_week_sow(2312, 86_400.5).unwrap(),
        sats: vec![sat(SvId::gps(5).unwrap(), 1.2e8 + 0.123), sat(SvId::new(GnssSystem::Galileo, 24).unwrap(), -3.5e7)],
    };
    let text = serde_json::to_string(&epoch).unwrap();
    assert!(text.contains(r#""sv":"E24""#), "{text}");
    assert_eq!(serde_json::from_str::<ObsEpoch>(&text).unwrap(), epoch);
}

proptest! {
    /// Every valid id of every system survives the round trip; every invalid number is refused.
    #[test]
    fn every_id_round_trips(k in 0usize..7, prn in 0u8..=255) {
        let system = GnssSystem::ALL[k];
        let text = format!("\"{}{prn:02}\"", system.letter());
        match SvId::new(system, prn) {
            Ok(sv) => {
                prop_assert_eq!(serde_json::to_string(&sv).unwrap(), text.clone());
                prop_assert_eq!(serde_json::from_str::<SvId>(&text).unwrap(), sv);
            }
            Err(_) => prop_assert!(serde_json::from_str::<SvId>(&text).is_err()),
        }
    }
}
