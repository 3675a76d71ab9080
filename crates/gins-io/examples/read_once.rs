//! Read one recording once and print its row count: `GINS_DATA=... cargo run --release -p gins-io --example
//! read_once -- kingston-imu` (also `kingston-raw-obs`, `drive-imu-gpst`, `drive-imu-raw`, `drive-pos`). For
//! instruction counts that do not depend on the machine's load, run the binary under
//! `valgrind --tool=callgrind` with `RAYON_NUM_THREADS=1`.

use std::path::PathBuf;

use gins_io::{HeightDatum, ImuReadOptions, kingston, rtklib};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = PathBuf::from(std::env::var_os("GINS_DATA").ok_or("set GINS_DATA")?);
    let k = data.join("navinst-kingston2008/csv");
    let r = data.join("rtklibexplorer-gnss-imu/drive_0708");
    let which = std::env::args().nth(1).unwrap_or_else(|| "kingston-imu".into());
    let n = match which.as_str() {
        "kingston-imu" => {
            kingston::read_imu(&k.join("imu_10hz.csv"), &ImuReadOptions { gps_week: 1485, ..Default::default() })?
                .samples
                .len()
        }
        "kingston-raw-obs" => kingston::read_raw_obs(&k.join("gps_raw_obs_1hz.csv"))?.len(),
        "drive-imu-gpst" => {
            rtklib::read_drive0708_imu_gpst(&r.join("imu_1934_raw_gpst.csv"), &ImuReadOptions::default())?.samples.len()
        }
        "drive-imu-raw" => rtklib::read_drive0708_imu_raw(
            &r.join("imu_1934.csv"),
            &r.join("imu_1934.csv.tag"),
            &ImuReadOptions::default(),
        )?
        .samples
        .len(),
        "drive-pos" => rtklib::read_pos(&r.join("gnss_1934_sf.pos"), HeightDatum::Msl { undulation_m: -17.0 })?.len(),
        other => return Err(format!("unknown file `{other}`").into()),
    };
    println!("{which}: {n} rows");
    Ok(())
}
