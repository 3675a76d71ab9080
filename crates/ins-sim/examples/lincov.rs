//! Linear covariance analysis of the 10 s outage on a simulated medium-dynamics route, SiIMU01 and the
//! HG1700-class IMU. `cargo run --release -p ins-sim --example lincov`.
use ins_sim::imu::ImuSpec;
use ins_sim::lincov::{OutageConfig, outage_analysis};
use ins_sim::trajectory::DriveSpec;

fn main() {
    let route = match DriveSpec::medium_dynamics().generate(4) {
        Ok(r) => r,
        Err(e) => return eprintln!("route: {e}"),
    };
    for imu in [ImuSpec::siimu01(), ImuSpec::hg1700()] {
        println!("== {} ==", imu.name);
        match outage_analysis(&imu, &route, &OutageConfig::default()) {
            Ok(a) => println!("{a}"),
            Err(e) => eprintln!("analysis: {e}"),
        }
    }
}
