//! A simulated drive written as a SiIMU01 serial capture (bytes + time marks), damaged, read back through
//! the gins reader, and navigated: what the receiver's IMU task does, end to end.

use std::io::Write;

use gins::io::{ImuReadOptions, sensor_to_body};
use gins::nav::Navigator;
use gins::nav::{Policy, Session};
use imu_siimu01::{FRAME_LEN, Mounting};
use ins_sim::{DriveConfig, SimulatedDrive};
use nalgebra::UnitQuaternion;

#[test]
fn a_damaged_capture_decodes_and_navigates_like_the_samples() {
    let mut c = DriveConfig::medium_dynamics();
    c.route.duration_s = 200.0;
    let drive = SimulatedDrive::simulate(&c, 11).unwrap();
    // The IMU is mounted yawed 90 deg and rolled 180 deg against the body (the Kingston-style RFU unit).
    let c_sb = sensor_to_body(std::f64::consts::PI, 0.0, std::f64::consts::FRAC_PI_2);
    let mount = Mounting::from_rotation(&UnitQuaternion::from_rotation_matrix(&c_sb));
    let latency_ns = 1_000_000;
    let stream = ins_sim::adapt::siimu01_stream(&drive.imu, &mount, latency_ns, 25.0).unwrap();
    let mut bytes = stream.bytes.clone();
    // Damage: flip one bit in three frames far apart (each is lost and counted, the rest decode).
    let damaged = [1000usize, 5000, 15000];
    for k in damaged {
        bytes[k * FRAME_LEN + 20] ^= 0x10;
    }
    let dir = std::env::temp_dir().join(format!("gins-capture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (bin, tag) = (dir.join("imu.bin"), dir.join("imu.bin.tag"));
    std::fs::write(&bin, &bytes).unwrap();
    // One mark per frame, as the receiver's interrupt gives them.
    let mut f = std::fs::File::create(&tag).unwrap();
    writeln!(f, "# byte_offset gps_week sow_s").unwrap();
    for (off, t) in &stream.marks {
        writeln!(f, "{off} {} {:.9}", t.week(), t.sow_s()).unwrap();
    }
    drop(f);
    // The transport latency (interval end to first byte) is the reader's time offset.
    let opts = ImuReadOptions {
        c_sb,
        nominal_dt_s: Some(0.01),
        time_offset_s: -(latency_ns as f64) * 1e-9,
        ..ImuReadOptions::default()
    };
    let gins::io::Capture { imu: data, stats } = gins::io::siimu01::read_capture(&bin, &tag, &opts).unwrap();
    assert_eq!(stats.samples as usize, drive.imu.len() - damaged.len());
    assert_eq!(stats.decoder.frames as usize, drive.imu.len() - damaged.len());
    assert_eq!(stats.decoder.lost_frames as usize, damaged.len());
    assert_eq!(data.gaps.len(), damaged.len(), "each lost frame is a 20 ms gap");
    // The decoded samples are the simulated ones to the quantisation (2^-33 rad, 2^-28 m/s per frame,
    // carried) and the same times.
    let mut it = data.samples.iter();
    for (k, s) in drive.imu.iter().enumerate() {
        if damaged.contains(&k) {
            continue;
        }
        let d = it.next().unwrap();
        assert_eq!(d.t_end, s.t_end);
        assert!((d.dtheta_rad - s.dtheta_rad).amax() < 3e-10 && (d.dv_mps - s.dv_mps).amax() < 1e-8, "sample {k}");
    }
    // Navigated: the lost frames are bridged (counted), and the solution stays within 2 cm of the one from
    // the undamaged samples.
    let mut rec = gins::paper::sim::recording(&drive);
    let clean = rec.clone();
    rec.imu = data.samples;
    let end = drive.config.start.add_seconds(199.0);
    let run = |r: &gins::nav::Recording| {
        let mut s = Session::new(Navigator::new(gins::paper::sim::nav_config(&drive)).unwrap());
        s.run_until(r, end, &Policy::gnss_only(), &r.fixes, &mut |_, _| {}).unwrap();
        s
    };
    let (a, b) = (run(&rec), run(&clean));
    assert_eq!(a.nav.counters().imu_gaps_bridged as usize, damaged.len());
    let d = (a.nav.state().unwrap().pos_e_m - b.nav.state().unwrap().pos_e_m).norm();
    assert!(d < 0.02, "capture vs samples: {d} m");
}
