//! UBX frames built from the protocol description (field offsets of the u-blox interface description,
//! written here independently of the decoder): decoding, resynchronisation, any chunking, and RAWX
//! into carrier-phase epochs.

use gins_rinex::ubx::{FixType, UbxDecoder, UbxMessage, encode_frame, rawx_to_obs_epochs};
use gins_rinex::{Error, parse_nav};
use gnss_obs::SvId;
use proptest::prelude::*;

fn put<const N: usize>(p: &mut [u8], o: usize, b: [u8; N]) {
    p[o..o + N].copy_from_slice(&b);
}

/// NAV-PVT at 2024-05-03 02:00:00 UTC (GPS 02:00:18, iTOW 439218000 ms), NYA1-like position.
fn nav_pvt() -> Vec<u8> {
    let mut p = vec![0u8; 92];
    put(&mut p, 0, 439_218_000u32.to_le_bytes());
    put(&mut p, 4, 2024u16.to_le_bytes());
    p[6..11].copy_from_slice(&[5, 3, 2, 0, 0]);
    p[11] = 0x07; // validDate, validTime, fullyResolved
    p[20] = 3; // 3-D
    p[21] = 0x01; // gnssFixOK
    p[23] = 11;
    put(&mut p, 24, 118_700_000i32.to_le_bytes()); // lon 11.87 deg
    put(&mut p, 28, 789_300_000i32.to_le_bytes()); // lat 78.93 deg
    put(&mut p, 32, 84_123i32.to_le_bytes()); // height 84.123 m
    put(&mut p, 36, 50_000i32.to_le_bytes());
    put(&mut p, 40, 1_500u32.to_le_bytes()); // hAcc 1.5 m
    put(&mut p, 44, 2_500u32.to_le_bytes());
    put(&mut p, 48, 1_000i32.to_le_bytes()); // velN 1 m/s
    put(&mut p, 52, (-2_000i32).to_le_bytes());
    put(&mut p, 56, 300i32.to_le_bytes());
    put(&mut p, 68, 120u32.to_le_bytes()); // sAcc 0.12 m/s
    encode_frame(0x01, 0x07, &p)
}

/// RAWX with one GPS L1 C/A measurement and one Galileo one.
fn rawx(tow_s: f64, pr_m: f64, cp_cyc: f64, lock_ms: u16, trk: u8) -> Vec<u8> {
    let mut p = vec![0u8; 16 + 64];
    put(&mut p, 0, tow_s.to_le_bytes());
    put(&mut p, 8, 2312u16.to_le_bytes());
    p[10] = 18;
    p[11] = 2;
    for (k, (gnss, sv)) in [(0u8, 15u8), (2, 24)].into_iter().enumerate() {
        let m = &mut p[16 + 32 * k..16 + 32 * (k + 1)];
        put(m, 0, pr_m.to_le_bytes());
        put(m, 8, cp_cyc.to_le_bytes());
        put(m, 16, (-1342.0f32).to_le_bytes());
        m[20] = gnss;
        m[21] = sv;
        put(m, 24, lock_ms.to_le_bytes());
        m[26] = 50;
        m[27] = 5; // 0.32 m
        m[28] = 3; // 0.012 cycles
        m[30] = trk;
    }
    encode_frame(0x02, 0x15, &p)
}

fn decode_all(bytes: &[u8], chunk: usize) -> Vec<Result<UbxMessage, Error>> {
    let mut d = UbxDecoder::new();
    let mut out = Vec::new();
    for c in bytes.chunks(chunk.max(1)) {
        d.feed(c, &mut out);
    }
    out
}

#[test]
fn nav_pvt_fields() {
    let out = decode_all(&nav_pvt(), 1000);
    let Ok(UbxMessage::NavPvt(p)) = &out[0] else { panic!("{out:?}") };
    assert_eq!((p.time.week(), p.time.sow_s()), (2312, 439_218.0));
    assert_eq!(p.fix_type, FixType::Fix3d);
    assert!(p.fix_ok);
    assert_eq!(p.num_sv, 11);
    assert!((p.position.lat_rad.to_degrees() - 78.93).abs() < 1e-9);
    assert!((p.position.height_m - 84.123).abs() < 1e-9);
    assert_eq!((p.h_acc_m, p.v_acc_m, p.s_acc_mps), (1.5, 2.5, 0.12));
    assert!((p.vel_ned_mps - nalgebra::Vector3::new(1.0, -2.0, 0.3)).norm() < 1e-12);
}

#[test]
fn rawx_fields_and_resync_after_corruption() {
    let good = rawx(439_200.0, 21_068_631.766, 110_716_535.46, 30_000, 0x0f);
    let mut bad = good.clone();
    let n = bad.len();
    bad[n - 10] ^= 0xff; // payload byte: checksum fails
    let mut stream = b"garbage\xb5".to_vec();
    stream.extend(&bad);
    stream.extend(&nav_pvt());
    stream.extend(&good);
    let out = decode_all(&stream, 7);
    let oks: Vec<&UbxMessage> = out.iter().filter_map(|r| r.as_ref().ok()).collect();
    assert_eq!(oks.len(), 2, "{out:?}");
    assert!(out.iter().any(|r| matches!(r, Err(Error::Ubx { field: "UBX checksum", .. }))));
    let UbxMessage::RxmRawx(e) = oks[1] else { panic!() };
    assert_eq!(e.meas.len(), 2);
    let m = e.meas[0];
    assert_eq!(m.sv, Some(SvId::gps(15).unwrap()));
    assert_eq!(
        (m.pseudorange_m, m.phase_cycles, m.lock_time_s, m.cn0_dbhz),
        (21_068_631.766, 110_716_535.46, 30.0, 50.0)
    );
    assert!((m.phase_sigma_cycles - 0.012).abs() < 1e-12 && (m.pseudorange_sigma_m - 0.32).abs() < 1e-12);
    assert_eq!(e.meas[1].sv.map(|s| s.to_string()), Some("E24".to_string()));
}

#[test]
fn rawx_into_carrier_phase_epochs() {
    let nav = parse_nav(
        r"     3.05           N: GNSS NAV DATA    G: GPS              RINEX VERSION / TYPE
                                                            END OF HEADER
G15 2024 05 03 02 00 00 1.548686996102E-04 4.092726157978E-12 0.000000000000E+00
     8.700000000000E+01-7.940625000000E+01 5.559874448230E-09 6.274489069655E-01
    -3.954395651817E-06 1.554453372955E-02 5.695968866348E-06 5.153642282486E+03
     4.392000000000E+05-1.844018697739E-07-1.820014657636E+00-2.980232238770E-08
     9.348261370666E-01 2.626250000000E+02 1.306212045729E+00-8.908585364053E-09
    -3.107272287506E-10 1.000000000000E+00 2.312000000000E+03 0.000000000000E+00
     2.000000000000E+00 0.000000000000E+00-1.024454832077E-08 8.700000000000E+01
     4.320180000000E+05 4.000000000000E+00
",
        "n.rnx",
    )
    .unwrap()
    .ephemeris_set()
    .unwrap();
    // lock 63 s, then capped at 64.5 s (continuous), then reset to 0.5 s (a slip)
    let mut bytes = rawx(439_200.0, 21_068_631.766, 110_716_535.46, 63_000, 0x0f);
    bytes.extend(rawx(439_201.0, 21_068_889.0, 110_717_888.0, 64_500, 0x0f));
    bytes.extend(rawx(439_202.0, 21_069_146.0, 110_719_240.0, 64_500, 0x0f));
    bytes.extend(rawx(439_203.0, 21_069_403.0, 110_720_592.0, 500, 0x0f));
    let epochs: Vec<_> = decode_all(&bytes, 64)
        .into_iter()
        .filter_map(|r| match r {
            Ok(UbxMessage::RxmRawx(e)) => Some(e),
            _ => None,
        })
        .collect();
    assert_eq!(epochs.len(), 4);
    let conv = rawx_to_obs_epochs(&epochs, &nav);
    let locks: Vec<f64> = conv.epochs.iter().map(|e| e.epoch.sats[0].lock_time_s).collect();
    assert_eq!(locks, vec![0.0, 1.0, 2.0, 0.0]);
    let c = conv.slips[&SvId::gps(15).unwrap()];
    assert_eq!((c.arcs, c.loss_of_lock), (2, 1));
    // only GPS L1 C/A goes in (the Galileo measurement has no GPS ephemeris to go with)
    assert!(conv.epochs.iter().all(|e| e.epoch.sats.len() == 1));
    // the satellite state from the ephemeris: between perigee and apogee of G15's orbit (sqrt(A) 5153.6,
    // e 0.0155: 26.15 to 26.97 thousand km)
    let r = conv.epochs[0].epoch.sats[0].sat_pos_e_m.norm();
    assert!(r > 2.614e7 && r < 2.698e7, "{r}");
}

proptest! {
    // Any chunking gives the same messages; garbage between frames never hides a good frame, and any
    // bytes at all never panic.
    #[test]
    fn chunking_and_garbage(chunk in 1usize..200, junk in proptest::collection::vec(any::<u8>(), 0..64)) {
        let mut stream = junk.clone();
        stream.extend(nav_pvt());
        stream.extend(&junk);
        stream.extend(rawx(439_200.0, 2.1e7, 1.1e8, 1000, 0x0f));
        let oks = decode_all(&stream, chunk).into_iter().filter(|r| r.is_ok()).count();
        let whole = decode_all(&stream, stream.len()).into_iter().filter(|r| r.is_ok()).count();
        prop_assert_eq!(oks, whole);
        prop_assert!(oks >= 2);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), chunk in 1usize..50) {
        let mut b = bytes.clone();
        if b.len() > 8 {
            b[0] = 0xB5;
            b[1] = 0x62;
        }
        let _ = decode_all(&b, chunk);
    }
}
