//! The run configuration: one TOML file describes a run (inputs and their formats, the IMU noise model, the
//! sensor-to-body rotation, lever arms, time offsets, state set, measurement models, alignment, output).
//!
//! - Every table denies unknown keys: a misspelt key is an error naming it (and its line), never silently
//!   ignored.
//! - Units are in the key names (`gyro_arw_deg_per_sqrt_h`, `time_offset_s`, `lever_arm_m`); the
//!   accessors ([`ImuNoise::to_si`], [`Rotation::to_c_sb`]) hand out SI.
//! - Paths are relative to the directory of the configuration file, or to the data directory when written as
//!   `${GINS_DATA}/...` (the `GINS_DATA` environment variable; a relative value is relative to the working
//!   directory). Every input file must exist: a missing one is an error naming the key and the resolved path.
//!
//! - `[imu.inject]` (`preset = "siimu01"`, `seed = 1`) injects the errors of a worse IMU class into the
//!   recorded samples at load time ([`InjectConfig`]): "a SiIMU01 on this drive". Pair it with the same
//!   `imu.preset` so the navigator's noise model is that class's.
//!
//! `configs/kingston.toml` and `configs/drive_0708.toml` in the repository are complete, commented examples;
//! `configs/kingston_siimu01.toml` is the Kingston drive with a SiIMU01 injected.
//!
//! ```
//! use gins_eval::config::{RunConfig, AlignmentMode, ImuFormat};
//! let dir = std::env::temp_dir().join(format!("gins-config-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! for f in ["imu.txt", "gnss.txt"] { std::fs::write(dir.join(f), "")?; }
//! let text = r#"
//! [inputs]
//! gps_week = 2200
//! imu = { path = "imu.txt", format = "kf-gins" }
//! gnss = { path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }
//! [imu]
//! sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
//! [imu.noise]
//! gyro_arw_deg_per_sqrt_h = 0.2
//! accel_vrw_mps_per_sqrt_h = 0.1
//! gyro_bias_instability_deg_per_h = 1.0
//! gyro_bias_tau_s = 3600.0
//! accel_bias_instability_mg = 0.1
//! accel_bias_tau_s = 3600.0
//! initial_gyro_bias_sigma_deg_per_h = 10.0
//! initial_accel_bias_sigma_mg = 1.0
//! [gnss]
//! antenna_lever_arm_m = [0.1, 0.0, -1.0]
//! [filter]
//! states = 15
//! [measurements]
//! position = true
//! [alignment]
//! mode = "nine-first"
//! [output]
//! solution = "out/solution.csv"
//! "#;
//! let path = dir.join("run.toml");
//! std::fs::write(&path, text)?;
//! let cfg = RunConfig::from_file_with_data_dir(&path, None)?;
//! assert_eq!(cfg.inputs.imu.format, ImuFormat::KfGins);
//! assert_eq!(cfg.alignment.mode, AlignmentMode::NineFirst);
//! assert_eq!(cfg.inputs.imu.path, dir.join("imu.txt"));
//! // A misspelt key is an error that names it.
//! std::fs::write(&path, text.replace("states = 15", "state = 15"))?;
//! let err = RunConfig::from_file_with_data_dir(&path, None).unwrap_err().to_string();
//! assert!(err.contains("state"), "{err}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;

use gins_io::{self as io, Error, HeightDatum, ImuReadOptions};

/// The name of the environment variable that points at the shared data directory.
pub const DATA_ENV: &str = "GINS_DATA";

/// A whole run.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// A free-text name for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Input files.
    pub inputs: Inputs,
    /// The IMU: mounting, time offset, noise model.
    pub imu: ImuConfig,
    /// GNSS antenna and timing.
    pub gnss: GnssConfig,
    /// Wheel pickoff / odometer (needed only with `measurements.wheel_speed`).
    #[serde(default)]
    pub wheel: Option<WheelConfig>,
    /// Non-holonomic constraint noise (with `measurements.nhc`; the navigator's 0.1 m/s without the table).
    #[serde(default)]
    pub nhc: Option<NhcConfig>,
    /// What is known at the start.
    #[serde(default)]
    pub initial: InitialConfig,
    /// The filter's state set.
    pub filter: FilterConfig,
    /// Which measurement models run.
    pub measurements: Measurements,
    /// How the navigator aligns.
    pub alignment: AlignmentConfig,
    /// Where the solution goes.
    pub output: OutputConfig,
    /// Online self-calibration: which installation parameters the filter estimates, with their priors.
    #[serde(default)]
    pub estimate: EstimateConfig,
    /// The configuration file this was read from (set by the loader).
    #[serde(skip)]
    pub source: PathBuf,
}

/// The input files of a run.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    /// GPS week for formats whose times are seconds of week only (Kingston CSVs, KF-GINS files).
    #[serde(default)]
    pub gps_week: Option<u32>,
    /// Geoid undulation `N` (geoid above ellipsoid), m, for every input whose `heights = "msl"`:
    /// ellipsoidal height = MSL height + N. One value serves a whole drive (N changes by centimetres over km).
    #[serde(default)]
    pub geoid_undulation_m: Option<f64>,
    /// The IMU recording.
    pub imu: InputFile<ImuFormat>,
    /// GNSS position fixes.
    pub gnss: InputFile<GnssFormat>,
    /// GNSS velocities in a file of their own (Kingston BESTGPSVEL).
    #[serde(default)]
    pub gnss_velocity: Option<InputFile<GnssVelocityFormat>>,
    /// A reference trajectory to compare with (not used by the filter).
    #[serde(default)]
    pub reference: Option<InputFile<ReferenceFormat>>,
    /// Wheel / vehicle speed.
    #[serde(default)]
    pub wheel_speed: Option<InputFile<WheelFormat>>,
    /// Raw GNSS observations (carrier phase for the double differences).
    #[serde(default)]
    pub raw_obs: Option<InputFile<RawObsFormat>>,
}

/// One input file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputFile<F> {
    /// The path (resolved by the loader: absolute afterwards).
    pub path: PathBuf,
    /// Its format.
    pub format: F,
    /// The height datum of the file's heights (formats with heights only; default ellipsoid).
    #[serde(default)]
    pub heights: Option<Heights>,
    /// A companion time-tag file (`drive0708-raw` IMU only), resolved like `path`.
    #[serde(default)]
    pub time_tag: Option<PathBuf>,
}

/// Height datum of a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Heights {
    /// Above the WGS84 ellipsoid.
    Ellipsoid,
    /// Above mean sea level (needs `inputs.geoid_undulation_m`).
    Msl,
}

/// IMU file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImuFormat {
    /// Kingston `imu_10hz.csv` ([`io::kingston::read_imu`]).
    KingstonCsv,
    /// drive_0708 `imu_1934_raw_gpst.csv` ([`io::rtklib::read_drive0708_imu_gpst`]).
    Drive0708Gpst,
    /// drive_0708 `imu_1934.csv` + `time_tag` ([`io::rtklib::read_drive0708_imu_raw`]).
    Drive0708Raw,
    /// KF-GINS increment text ([`io::kfgins::read_imu`]).
    KfGins,
    /// A SiIMU01 serial capture + `time_tag` marks ([`io::siimu01::read_capture`]).
    Siimu01Capture,
}

/// GNSS position formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GnssFormat {
    /// Kingston `bestgpspos_1hz.csv`.
    KingstonBestgpspos,
    /// RTKLIB `.pos`.
    RtklibPos,
    /// KF-GINS GNSS text.
    KfGins,
}

/// GNSS velocity formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GnssVelocityFormat {
    /// Kingston `bestgpsvel_1hz.csv`.
    KingstonBestgpsvel,
}

/// Reference trajectory formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceFormat {
    /// Kingston `inspva_ref_1hz.csv`.
    KingstonInspva,
    /// KF-GINS `.nav`.
    KfGinsNav,
    /// An RTKLIB `.pos` (position and velocity only; attitude NaN).
    RtklibPos,
}

/// Wheel speed formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WheelFormat {
    /// Kingston `obd_speed_1hz.csv`.
    KingstonObd,
}

/// Raw observation formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RawObsFormat {
    /// Kingston `gps_raw_obs_1hz.csv`.
    KingstonRawObs,
}

/// Euler angles (ZYX) of the body frame with respect to the sensor frame, degrees; see
/// [`io::sensor_to_body`].
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotation {
    /// Roll, deg.
    pub roll_deg: f64,
    /// Pitch, deg.
    pub pitch_deg: f64,
    /// Yaw, deg.
    pub yaw_deg: f64,
}

impl Rotation {
    /// `C_s^b`, sensor to body.
    pub fn to_c_sb(&self) -> Rotation3<f64> {
        io::sensor_to_body(self.roll_deg.to_radians(), self.pitch_deg.to_radians(), self.yaw_deg.to_radians())
    }
}

/// The IMU.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuConfig {
    /// Rotation from the sensor axes to the body (FRD) axes.
    pub sensor_to_body: Rotation,
    /// Added to every IMU time stamp, s.
    #[serde(default)]
    pub time_offset_s: f64,
    /// Nominal output rate, Hz (default: from the median interval of the file).
    #[serde(default)]
    pub nominal_rate_hz: Option<f64>,
    /// A named IMU class whose values serve for every `[imu.noise]` key not given.
    #[serde(default)]
    pub preset: Option<ImuPreset>,
    /// The noise and error model; every key optional with a preset, all required without one.
    #[serde(default)]
    pub noise: ImuNoise,
    /// Take the white noise per axis (and the bias instability where the Allan curve reaches its floor)
    /// from the recording's static segments ([`crate::noise`], what `gins noise` prints) instead of
    /// `[imu.noise]`; the run fails when the recording has no static segment long enough. The other
    /// `[imu.noise]` keys (correlation times, initial sigmas, the bias instabilities as a fallback) stay.
    #[serde(default)]
    pub noise_from_data: bool,
    /// Errors of a worse IMU class injected into the recorded samples right after reading (`[imu.inject]`).
    #[serde(default)]
    pub inject: Option<InjectConfig>,
}

/// `[imu.inject]`: make a recording of a good IMU look like one of a worse class. After the IMU file is
/// read (and rotated to the body frame), one seeded realisation of the preset's error model (ins-sim's
/// `ImuSpec`: turn-on bias, Gauss-Markov bias instability, angle and velocity random walk, scale factor,
/// misalignment, gyro g-sensitivity) is applied to every sample ([`crate::load::inject_imu`]). The recording's
/// own errors stay in; the injected ones should be much larger (a SiIMU01 on an HG1700-class recording: about
/// 100 times the gyro bias). The navigator's noise model is still `imu.preset` / `[imu.noise]`: set it to the
/// injected class (`imu.preset = "siimu01"`), not to the recording's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InjectConfig {
    /// The IMU class whose errors are injected.
    pub preset: ImuPreset,
    /// The seed of the realisation (the same seed and recording give the same samples bit for bit).
    pub seed: u64,
}

/// IMU classes with their error figures ([`ins_core::ImuSpec`]'s presets).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImuPreset {
    /// The BAE SiIMU01 of the paper (Table 2 and the inputs of Tables 5 and 6).
    Siimu01,
    /// A Honeywell HG1700-class tactical IMU (published class values, not a data sheet).
    Hg1700,
    /// A consumer (phone / automotive) MEMS IMU (class values).
    ConsumerMems,
}

impl ImuPreset {
    /// The preset's IMU specification: the workspace's one set of presets, [`ins_core::ImuSpec`] (each
    /// value's source is in its documentation).
    pub fn spec(self) -> ins_core::ImuSpec {
        match self {
            ImuPreset::Siimu01 => ins_core::ImuSpec::siimu01(),
            ImuPreset::Hg1700 => ins_core::ImuSpec::hg1700(),
            ImuPreset::ConsumerMems => ins_core::ImuSpec::consumer_mems(),
        }
    }

    /// The preset's figures in this file's datasheet units (per axis where the preset has axes).
    pub fn noise(self) -> ImuNoise {
        let s = self.spec();
        let (g, a) = (&s.gyro, &s.accel);
        let deg = core::f64::consts::PI / 180.0;
        let per_h = |radps: f64| radps / deg * 3600.0;
        let mg = |mps2: f64| mps2 / MPS2_PER_MG;
        ImuNoise {
            gyro_arw_deg_per_sqrt_h: Some(PerAxis::from(g.arw_rad_per_rts / deg * 60.0)),
            accel_vrw_mps_per_sqrt_h: Some(PerAxis::from(a.vrw_mps_per_rts * 60.0)),
            gyro_bias_instability_deg_per_h: Some(PerAxis::from(g.bias_instability_radps.map(per_h))),
            gyro_bias_tau_s: Some(g.bias_corr_time_s),
            accel_bias_instability_mg: Some(PerAxis::from(a.bias_instability_mps2.map(mg))),
            accel_bias_tau_s: Some(a.bias_corr_time_s),
            initial_gyro_bias_sigma_deg_per_h: Some(per_h(g.turn_on_bias_radps)),
            initial_accel_bias_sigma_mg: Some(mg(a.turn_on_bias_mps2)),
            initial_gyro_z_column_sigma_ppm: Some(g.scale_factor.max(g.misalignment_rad) * 1e6),
            initial_gyro_scale_sigma_ppm: Some(g.scale_factor * 1e6),
            initial_accel_scale_sigma_ppm: Some(a.scale_factor * 1e6),
        }
    }
}

/// A value per body axis (x, y, z), written as one number (the same on every axis) or exactly three.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PerAxis {
    /// One value for the three axes.
    All(f64),
    /// Body x, y, z.
    Axes([f64; 3]),
}

impl PerAxis {
    /// The three values, x, y, z.
    pub fn to_vector(self) -> Vector3<f64> {
        match self {
            PerAxis::All(v) => Vector3::repeat(v),
            PerAxis::Axes(a) => Vector3::from(a),
        }
    }
}

impl From<Vector3<f64>> for PerAxis {
    /// Three equal values become [`PerAxis::All`].
    fn from(v: Vector3<f64>) -> Self {
        if v.x == v.y && v.y == v.z { PerAxis::All(v.x) } else { PerAxis::Axes([v.x, v.y, v.z]) }
    }
}

impl std::fmt::Display for PerAxis {
    /// As it is written in the file: `2.6` or `[2.6, 16.3, 0.59]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PerAxis::All(v) => write!(f, "{v}"),
            PerAxis::Axes([x, y, z]) => write!(f, "[{x}, {y}, {z}]"),
        }
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = PerAxis;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, or exactly 3 numbers (body x, y, z)")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                <[f64; 3]>::try_from(v.as_slice()).map(PerAxis::Axes).map_err(|_| {
                    serde::de::Error::custom(format!(
                        "expected one number or exactly 3 numbers (body x, y, z), found {}",
                        v.len()
                    ))
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// The IMU noise and error model, in datasheet units (the names say which). Each key is optional when
/// `imu.preset` is set (the preset's value serves) and required otherwise. The white noise and the bias
/// instabilities are per body axis (FRD, after `sensor_to_body`): one number for all three axes or three
/// (`gyro_arw_deg_per_sqrt_h = [2.6, 16.3, 0.59]`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuNoise {
    /// Gyro angle random walk, deg/sqrt(h), per body axis.
    pub gyro_arw_deg_per_sqrt_h: Option<PerAxis>,
    /// Accelerometer velocity random walk, (m/s)/sqrt(h), per body axis.
    pub accel_vrw_mps_per_sqrt_h: Option<PerAxis>,
    /// Gyro bias instability (1-sigma of the Gauss-Markov bias), deg/h, per body axis.
    pub gyro_bias_instability_deg_per_h: Option<PerAxis>,
    /// Correlation time of the gyro bias, s.
    pub gyro_bias_tau_s: Option<f64>,
    /// Accelerometer bias instability (1-sigma of the Gauss-Markov bias), milli-g (1 mg = 9.80665e-3 m/s^2),
    /// per body axis.
    pub accel_bias_instability_mg: Option<PerAxis>,
    /// Correlation time of the accelerometer bias, s.
    pub accel_bias_tau_s: Option<f64>,
    /// Prior 1-sigma of the gyro bias when its states come in (turn-on repeatability), deg/h.
    pub initial_gyro_bias_sigma_deg_per_h: Option<f64>,
    /// Prior 1-sigma of the accelerometer bias, mg.
    pub initial_accel_bias_sigma_mg: Option<f64>,
    /// Prior 1-sigma of the z column of the gyro error matrix (z scale factor, x/y non-orthogonality to z),
    /// ppm; used by the 18-state set.
    pub initial_gyro_z_column_sigma_ppm: Option<f64>,
    /// Prior 1-sigma of each gyro scale factor, ppm; used by the 21-state set.
    pub initial_gyro_scale_sigma_ppm: Option<f64>,
    /// Prior 1-sigma of each accelerometer scale factor, ppm; used by the 21-state set.
    pub initial_accel_scale_sigma_ppm: Option<f64>,
}

/// [`ImuNoise`] in SI, every value present (per body axis x, y, z where the file has axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoiseSi {
    /// Gyro angle random walk, rad/sqrt(s) (the square root of the rate-noise PSD, rad^2/s).
    pub gyro_arw_rad_per_sqrt_s: Vector3<f64>,
    /// Accelerometer velocity random walk, (m/s)/sqrt(s).
    pub accel_vrw_mps_per_sqrt_s: Vector3<f64>,
    /// Gyro bias instability 1-sigma, rad/s.
    pub gyro_bias_sigma_radps: Vector3<f64>,
    /// Gyro bias correlation time, s.
    pub gyro_bias_tau_s: f64,
    /// Accelerometer bias instability 1-sigma, m/s^2.
    pub accel_bias_sigma_mps2: Vector3<f64>,
    /// Accelerometer bias correlation time, s.
    pub accel_bias_tau_s: f64,
    /// Prior gyro bias 1-sigma, rad/s.
    pub initial_gyro_bias_sigma_radps: f64,
    /// Prior accelerometer bias 1-sigma, m/s^2.
    pub initial_accel_bias_sigma_mps2: f64,
    /// Prior 1-sigma of the gyro z column (dimensionless), if given (the 18-state set needs it).
    pub initial_gyro_z_column_sigma: Option<f64>,
    /// Prior 1-sigma of each gyro scale factor (dimensionless), if given (the 21-state set needs it).
    pub initial_gyro_scale_sigma: Option<f64>,
    /// Prior 1-sigma of each accelerometer scale factor (dimensionless), if given (21 states).
    pub initial_accel_scale_sigma: Option<f64>,
}

/// m/s^2 per milli-g.
pub const MPS2_PER_MG: f64 = 9.80665e-3;

/// Radians per degree.
const RAD_PER_DEG: f64 = core::f64::consts::PI / 180.0;
/// The navigator's limits ([`gins_nav::MAX_ARW_RAD_PER_SQRT_S`], [`gins_nav::MAX_VRW_MPS_PER_SQRT_S`],
/// [`gins_nav::MAX_GYRO_BIAS_RADPS`], [`gins_nav::MAX_ACCEL_BIAS_MPS2`]) in the keys' units (100 deg/sqrt(h),
/// 60 (m/s)/sqrt(h), 36 000 deg/h, 200 mg; the conversions are exact for these values).
const MAX_ARW_DEG_PER_SQRT_H: f64 = gins_nav::MAX_ARW_RAD_PER_SQRT_S * 60.0 / RAD_PER_DEG;
const MAX_VRW_MPS_PER_SQRT_H: f64 = gins_nav::MAX_VRW_MPS_PER_SQRT_S * 60.0;
const MAX_GYRO_BIAS_DEG_PER_H: f64 = gins_nav::MAX_GYRO_BIAS_RADPS * 3600.0 / RAD_PER_DEG;
const MAX_ACCEL_BIAS_MG: f64 = gins_nav::MAX_ACCEL_BIAS_MPS2 / MPS2_PER_MG;

/// The ranges a noise figure may take, in its key's unit: beyond them no IMU class exists, so the value is
/// a typo or a unit mix-up. The upper limits of the noise densities and bias sigmas are the navigator's.
const NOISE_RANGES: [(&str, f64, f64); 11] = [
    ("gyro_arw_deg_per_sqrt_h", 1e-4, MAX_ARW_DEG_PER_SQRT_H),
    ("accel_vrw_mps_per_sqrt_h", 1e-5, MAX_VRW_MPS_PER_SQRT_H),
    ("gyro_bias_instability_deg_per_h", 1e-5, MAX_GYRO_BIAS_DEG_PER_H),
    ("gyro_bias_tau_s", 1.0, 1e7),
    ("accel_bias_instability_mg", 1e-5, MAX_ACCEL_BIAS_MG),
    ("accel_bias_tau_s", 1.0, 1e7),
    ("initial_gyro_bias_sigma_deg_per_h", 1e-4, MAX_GYRO_BIAS_DEG_PER_H),
    ("initial_accel_bias_sigma_mg", 1e-4, MAX_ACCEL_BIAS_MG),
    ("initial_gyro_z_column_sigma_ppm", 0.1, 1e5),
    ("initial_gyro_scale_sigma_ppm", 0.1, 1e5),
    ("initial_accel_scale_sigma_ppm", 0.1, 1e5),
];

impl ImuNoise {
    fn values(&self) -> [Option<PerAxis>; 11] {
        let one = |v: Option<f64>| v.map(PerAxis::All);
        [
            self.gyro_arw_deg_per_sqrt_h,
            self.accel_vrw_mps_per_sqrt_h,
            self.gyro_bias_instability_deg_per_h,
            one(self.gyro_bias_tau_s),
            self.accel_bias_instability_mg,
            one(self.accel_bias_tau_s),
            one(self.initial_gyro_bias_sigma_deg_per_h),
            one(self.initial_accel_bias_sigma_mg),
            one(self.initial_gyro_z_column_sigma_ppm),
            one(self.initial_gyro_scale_sigma_ppm),
            one(self.initial_accel_scale_sigma_ppm),
        ]
    }

    /// The model in SI, with the preset's values where a key is not given: deg -> rad, h -> s
    /// (`1/sqrt(h) = 1/60 /sqrt(s)`), mg -> m/s^2, ppm -> 1. Errors name the missing or out-of-range key
    /// (and the axis of a per-axis key). The first eight keys are always needed; the z-column and
    /// scale-factor priors only by the state sets that estimate them (the loader checks).
    pub fn to_si(&self, preset: Option<ImuPreset>) -> Result<ImuNoiseSi, String> {
        self.to_si_with(preset, false)
    }

    /// [`ImuNoise::to_si`]; with `white_from_data` (`imu.noise_from_data`) the two white-noise keys may be
    /// missing and are NaN then, for the loader to fill from the recording.
    pub fn to_si_with(&self, preset: Option<ImuPreset>, white_from_data: bool) -> Result<ImuNoiseSi, String> {
        let base = preset.map(ImuPreset::noise).unwrap_or_default().values();
        let mut v = [None; 11];
        for (k, ((name, lo, hi), (mine, theirs))) in NOISE_RANGES.iter().zip(self.values().iter().zip(base)).enumerate()
        {
            let Some(x) = mine.or(theirs) else {
                if white_from_data && k < 2 {
                    v[k] = Some(Vector3::repeat(f64::NAN));
                    continue;
                }
                if k < 8 {
                    return Err(format!(
                        "`imu.noise.{name}` is missing: give it, or an `imu.preset` (siimu01, hg1700, consumer-mems)"
                    ));
                }
                continue;
            };
            v[k] = Some(per_axis_in_range(&format!("imu.noise.{name}"), x, *lo, *hi)?);
        }
        let a: Vec<Vector3<f64>> = v[..8].iter().map(|x| x.unwrap_or_default()).collect();
        let b = [v[8], v[9], v[10]].map(|x| x.map(|x| x.x * 1e-6));
        let deg = core::f64::consts::PI / 180.0;
        Ok(ImuNoiseSi {
            gyro_arw_rad_per_sqrt_s: a[0] * deg / 60.0,
            accel_vrw_mps_per_sqrt_s: a[1] / 60.0,
            gyro_bias_sigma_radps: a[2] * deg / 3600.0,
            gyro_bias_tau_s: a[3].x,
            accel_bias_sigma_mps2: a[4] * MPS2_PER_MG,
            accel_bias_tau_s: a[5].x,
            initial_gyro_bias_sigma_radps: a[6].x * deg / 3600.0,
            initial_accel_bias_sigma_mps2: a[7].x * MPS2_PER_MG,
            initial_gyro_z_column_sigma: b[0],
            initial_gyro_scale_sigma: b[1],
            initial_accel_scale_sigma: b[2],
        })
    }
}

/// The three values of a per-axis key, each finite and in `[lo, hi]`; the error names the key, the axis
/// and the value.
pub fn per_axis_in_range(key: &str, v: PerAxis, lo: f64, hi: f64) -> Result<Vector3<f64>, String> {
    let x = v.to_vector();
    for (axis, x) in ["x", "y", "z"].iter().zip(x.iter()) {
        if !(x.is_finite() && *x >= lo && *x <= hi) {
            let which = if matches!(v, PerAxis::All(_)) { String::new() } else { format!(" (body {axis})") };
            return Err(format!("`{key}` = {v}: {x}{which} outside [{lo}, {hi}], no IMU class has that"));
        }
    }
    Ok(x)
}

/// What is known at the start (all optional; the position always comes from the first fix).
#[derive(Clone, Copy, Debug, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Initial IMU velocity north, east, down, m/s.
    #[serde(default, deserialize_with = "opt_vec3")]
    pub velocity_ned_mps: Option<[f64; 3]>,
    /// Its 1-sigma, m/s (default 0.5).
    #[serde(default)]
    pub velocity_sigma_mps: Option<f64>,
    /// Initial roll, pitch, heading of the body frame, deg.
    #[serde(default, deserialize_with = "opt_vec3")]
    pub attitude_deg: Option<[f64; 3]>,
    /// Their 1-sigma, deg (required with `attitude_deg`).
    #[serde(default, deserialize_with = "opt_vec3")]
    pub attitude_sigma_deg: Option<[f64; 3]>,
    /// Initial gyro bias estimate, body x, y, z, deg/h.
    #[serde(default, deserialize_with = "opt_vec3")]
    pub gyro_bias_deg_per_h: Option<[f64; 3]>,
    /// Initial accelerometer bias estimate, body x, y, z, mg.
    #[serde(default, deserialize_with = "opt_vec3")]
    pub accel_bias_mg: Option<[f64; 3]>,
}

/// The GNSS antenna and timing.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssConfig {
    /// Antenna phase centre from the IMU (body origin), body FRD, m (exactly 3 numbers).
    #[serde(deserialize_with = "vec3")]
    pub antenna_lever_arm_m: [f64; 3],
    /// Added to every GNSS time stamp, s.
    #[serde(default)]
    pub time_offset_s: f64,
    /// Multiplies the position sigmas the receiver reports (1 = trust them).
    #[serde(default = "one")]
    pub position_sigma_scale: f64,
    /// Lower bound on the position sigma used by the filter, m (RTK fixes report 1 cm; the lever arm and time
    /// alignment are not that good).
    #[serde(default)]
    pub min_position_sigma_m: f64,
    /// Velocity 1-sigma where the file gives none, m/s.
    #[serde(default)]
    pub velocity_sigma_mps: Option<f64>,
    /// The receiver's velocity latency against its own positions, s: a velocity tagged `t` is the antenna's
    /// at `t - velocity_latency_s` (from the receiver's documentation; default 0).
    #[serde(default)]
    pub velocity_latency_s: f64,
    /// Measure that latency from the fixes instead (the velocities against the central differences of the
    /// positions, [`crate::calibration::velocity_latency_from_positions`]): needs fixes that carry velocities
    /// and positions at the centimetre level (RTK); the run fails, saying why, where they cannot resolve it.
    #[serde(default)]
    pub velocity_latency_from_positions: bool,
    /// Carrier-phase sigma floor at the zenith for the double differences, m (scaled by 1 / sin(elevation);
    /// default 0.003 m).
    #[serde(default)]
    pub carrier_phase_sigma_m: Option<f64>,
}

fn one() -> f64 {
    1.0
}

/// Exactly three numbers (serde's array impl would let a TOML array of 4 through, truncated).
fn vec3<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::custom(format!("expected exactly 3 numbers (x, y, z), found {}", v.len())))
}

fn opt_vec3<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    vec3(d).map(Some)
}

impl GnssConfig {
    /// The lever arm as a vector, body FRD, m.
    pub fn antenna_lever_arm_b_m(&self) -> Vector3<f64> {
        Vector3::from(self.antenna_lever_arm_m)
    }

    /// The position sigmas the filter should use for reported ones: scaled by `position_sigma_scale`, then
    /// no smaller than `min_position_sigma_m`, m.
    pub fn effective_sigma_ned_m(&self, reported_m: &Vector3<f64>) -> Vector3<f64> {
        reported_m.map(|s| (s * self.position_sigma_scale).max(self.min_position_sigma_m))
    }
}

/// The wheel pickoff.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    /// The wheel contact point (or the axle centre) from the IMU, body FRD, m (exactly 3 numbers).
    #[serde(deserialize_with = "vec3")]
    pub lever_arm_m: [f64; 3],
    /// Added to every speed time stamp, s.
    #[serde(default)]
    pub time_offset_s: f64,
    /// 1-sigma of a speed measurement, m/s.
    pub speed_sigma_mps: f64,
}

impl WheelConfig {
    /// The lever arm as a vector, body FRD, m.
    pub fn lever_arm_b_m(&self) -> Vector3<f64> {
        Vector3::from(self.lever_arm_m)
    }
}

/// `[nhc]`: the sigmas of the non-holonomic constraints, i.e. how far the constrained point's lateral and
/// vertical velocity in the vehicle frame stray from zero (body sway, suspension, skid), m/s.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NhcConfig {
    /// Lateral (vehicle y) sigma, m/s.
    pub lateral_sigma_mps: f64,
    /// Vertical (vehicle z) sigma, m/s.
    pub vertical_sigma_mps: f64,
}

/// Extra state blocks beyond the base set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExtraState {
    /// Odometer scale factor (1 state).
    OdometerScale,
    /// GNSS antenna lever arm (3 states).
    AntennaLeverArm,
    /// Full gyro scale factors and misalignments beyond the 18-state z column.
    GyroScaleMisalignment,
    /// Accelerometer scale factors and misalignments.
    AccelScaleMisalignment,
}

/// The base state set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateSet {
    /// Position, velocity, attitude.
    Nine,
    /// ... plus gyro and accelerometer biases.
    Fifteen,
    /// ... plus the z column of the gyro error matrix.
    Eighteen,
    /// 15 plus the three gyro and three accelerometer scale factors (as KF-GINS).
    TwentyOne,
}

impl StateSet {
    /// Its dimension.
    pub fn dimension(self) -> usize {
        match self {
            StateSet::Nine => 9,
            StateSet::Fifteen => 15,
            StateSet::Eighteen => 18,
            StateSet::TwentyOne => 21,
        }
    }
}

impl<'de> Deserialize<'de> for StateSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match u32::deserialize(d)? {
            9 => Ok(StateSet::Nine),
            15 => Ok(StateSet::Fifteen),
            18 => Ok(StateSet::Eighteen),
            21 => Ok(StateSet::TwentyOne),
            n => Err(serde::de::Error::custom(format!("states = {n}: expected 9, 15, 18 or 21"))),
        }
    }
}

/// The filter.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterConfig {
    /// The base state set (9, 15, 18 or 21) once aligned.
    pub states: StateSet,
    /// More blocks.
    #[serde(default)]
    pub extra_states: Vec<ExtraState>,
    /// Robust weighting of the updates (defaults: the navigator's).
    #[serde(default)]
    pub robust: Option<RobustConfig>,
}

/// Robust weighting (IGG-III) and fault handling; each key optional.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustConfig {
    /// Normalised innovation (sigmas per degree of freedom) below which a measurement has full weight.
    #[serde(default)]
    pub downweight_from_sigma: Option<f64>,
    /// Normalised innovation above which a measurement is rejected.
    #[serde(default)]
    pub reject_from_sigma: Option<f64>,
    /// The fault window, s: a fix fault (a run of fixes that jumped against the INS) whose last seconds
    /// show one offset after this long re-anchors the position; shorter faults are bridged
    /// ([`gins_nav::RobustConfig::fault_window_s`]).
    #[serde(default)]
    pub fault_window_s: Option<f64>,
    /// Adapt the noise to the innovations the fault detector accepts: the fixes' sigma scale and a fading
    /// memory for an optimistic IMU model ([`gins_nav::RobustConfig::adapt_noise`]).
    #[serde(default)]
    pub adapt_noise: Option<bool>,
}

/// Measurement models, each on or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measurements {
    /// GNSS position (with the antenna lever arm).
    #[serde(default)]
    pub position: bool,
    /// GNSS velocity.
    #[serde(default)]
    pub velocity: bool,
    /// Time-differenced carrier-phase double differences (needs `inputs.raw_obs`).
    #[serde(default)]
    pub double_differences: bool,
    /// Wheel speed (needs `inputs.wheel_speed` and `[wheel]`).
    #[serde(default)]
    pub wheel_speed: bool,
    /// Non-holonomic constraints.
    #[serde(default)]
    pub nhc: bool,
    /// Zero-velocity updates at rest.
    #[serde(default)]
    pub zupt: bool,
}

/// Alignment modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AlignmentMode {
    /// The paper's procedure: 9 states until heading is validated, then the full set.
    NineFirst,
    /// Every state from the start (the paper's Table 11 comparison).
    AllStates,
}

/// Alignment.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlignmentConfig {
    /// The mode.
    pub mode: AlignmentMode,
    /// A starting heading, deg (otherwise from motion).
    #[serde(default)]
    pub initial_heading_deg: Option<f64>,
    /// 1-sigma of the starting heading, deg: of `initial_heading_deg` when given, else of the heading taken
    /// from the GNSS track (default 5).
    #[serde(default)]
    pub initial_heading_sigma_deg: Option<f64>,
    /// Speed above which the GNSS velocity direction is trusted as heading, m/s.
    #[serde(default)]
    pub min_speed_mps: Option<f64>,
}

/// Output.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// The solution CSV (resolved like the inputs; need not exist).
    pub solution: PathBuf,
}

// ---- [estimate]: online self-calibration ----------------------------------------------------------------

/// `[estimate]`: the installation parameters the filter estimates online, each with its prior (a random
/// constant: an installation does not change during a run). Every key is optional; a parameter not given is
/// not a state. Each block enters with the full state set (after alignment, like the bias states).
///
/// ```toml
/// [estimate]
/// time_offset = { initial_s = 0.0, sigma_s = 0.1 }   # IMU-to-GNSS, after `imu.time_offset_s`
/// # or time_offset = { initial_from_turns = true, sigma_s = 0.1 }: the start measured on the recording
/// antenna_lever_arm = { sigma_m = 0.5 }              # starts at `gnss.antenna_lever_arm_m`
/// mounting = { sigma_deg = 2.0 }                     # IMU-to-vehicle, for NHC and the wheel
/// wheel_scale = { sigma_ppm = 20000.0 }
/// wheel_latency = { initial_s = 0.0, sigma_s = 0.3 }
/// wheel_lever_arm = { sigma_m = 0.5 }                # starts at `wheel.lever_arm_m`
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateConfig {
    /// IMU-to-GNSS time offset: the GNSS time tag of an event is its IMU time tag (after
    /// `imu.time_offset_s`) plus the offset, so the estimate is what `imu.time_offset_s` still lacks.
    #[serde(default)]
    pub time_offset: Option<TimePrior>,
    /// GNSS antenna lever arm, starting at `gnss.antenna_lever_arm_m`.
    #[serde(default)]
    pub antenna_lever_arm: Option<LengthPrior>,
    /// IMU-to-vehicle mounting roll, pitch, yaw (used by NHC and the wheel speed).
    #[serde(default)]
    pub mounting: Option<AnglePrior>,
    /// Wheel scale-factor error (measured speed = `(1 + k)` true speed).
    #[serde(default)]
    pub wheel_scale: Option<ScalePrior>,
    /// Wheel-speed latency: the speed output at `t` is the speed at `t - latency`.
    #[serde(default)]
    pub wheel_latency: Option<TimePrior>,
    /// Wheel lever arm, starting at `wheel.lever_arm_m`.
    #[serde(default)]
    pub wheel_lever_arm: Option<LengthPrior>,
}

/// A time parameter's start and prior.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimePrior {
    /// Starting value, s (default 0).
    #[serde(default)]
    pub initial_s: f64,
    /// Prior 1-sigma, s.
    pub sigma_s: f64,
    /// `time_offset` only: start from the offset measured on the recording, the IMU's yaw rate against the
    /// course rate of the position fixes ([`crate::calibration::imu_time_offset_from_turns`]), instead of
    /// `initial_s`; the run fails, saying why, where the data cannot resolve it.
    #[serde(default)]
    pub initial_from_turns: bool,
}

/// A lever arm's prior (it starts at the configured lever arm).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LengthPrior {
    /// Prior 1-sigma per body axis, m.
    pub sigma_m: f64,
}

/// The mounting's start and prior.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnglePrior {
    /// Starting roll, pitch, yaw of the vehicle frame against the body frame, deg (default 0, 0, 0).
    #[serde(default, deserialize_with = "opt_vec3")]
    pub initial_deg: Option<[f64; 3]>,
    /// Prior 1-sigma per axis, deg.
    pub sigma_deg: f64,
}

/// A scale factor's start and prior.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalePrior {
    /// Starting scale-factor error, ppm (default 0).
    #[serde(default)]
    pub initial_ppm: f64,
    /// Prior 1-sigma, ppm.
    pub sigma_ppm: f64,
}

impl RunConfig {
    /// The `[estimate]` checks: each prior positive and within a physical bound, each starting value within
    /// one, each parameter observable by a measurement that runs, and none given twice.
    fn check_estimate(&self) -> Result<(), Error> {
        let e = &self.estimate;
        let m = &self.measurements;
        // (key, value, lower bound exclusive, upper bound inclusive)
        let mut checks: Vec<(&str, f64, f64, f64)> = Vec::new();
        let mut start: Vec<(&str, f64, f64)> = Vec::new();
        if let Some(t) = e.time_offset {
            checks.push(("estimate.time_offset.sigma_s", t.sigma_s, 0.0, 10.0));
            start.push(("estimate.time_offset.initial_s", t.initial_s, 10.0));
        }
        if e.time_offset.is_some_and(|t| t.initial_from_turns && t.initial_s != 0.0) {
            return Err(self.bad(
                "`estimate.time_offset`: `initial_s` and `initial_from_turns = true` both give the start: keep one"
                    .into(),
            ));
        }
        if e.wheel_latency.is_some_and(|t| t.initial_from_turns) {
            return Err(self.bad(
                "`estimate.wheel_latency.initial_from_turns`: only the IMU time offset is measured from the turns"
                    .into(),
            ));
        }
        if let Some(t) = e.wheel_latency {
            checks.push(("estimate.wheel_latency.sigma_s", t.sigma_s, 0.0, 10.0));
            start.push(("estimate.wheel_latency.initial_s", t.initial_s, 10.0));
        }
        if let Some(l) = e.antenna_lever_arm {
            checks.push(("estimate.antenna_lever_arm.sigma_m", l.sigma_m, 0.0, 10.0));
        }
        if let Some(l) = e.wheel_lever_arm {
            checks.push(("estimate.wheel_lever_arm.sigma_m", l.sigma_m, 0.0, 10.0));
        }
        if let Some(a) = e.mounting {
            checks.push(("estimate.mounting.sigma_deg", a.sigma_deg, 0.0, 30.0));
            start.extend(a.initial_deg.iter().flatten().map(|v| ("estimate.mounting.initial_deg", *v, 180.0)));
        }
        if let Some(k) = e.wheel_scale {
            checks.push(("estimate.wheel_scale.sigma_ppm", k.sigma_ppm, 0.0, 500_000.0));
            start.push(("estimate.wheel_scale.initial_ppm", k.initial_ppm, 500_000.0));
        }
        for (k, v, lo, hi) in checks {
            if !(v.is_finite() && v > lo && v <= hi) {
                return Err(self.bad(format!("`{k}` = {v}: must be a number in ({lo}, {hi}]")));
            }
        }
        for (k, v, max) in start {
            if !(v.is_finite() && v.abs() <= max) {
                return Err(self.bad(format!("`{k}` = {v}: must be finite and within +-{max}")));
            }
        }
        let refuse = |reason: &str| Err(self.bad(reason.to_string()));
        if self.filter.states == StateSet::Nine && *e != EstimateConfig::default() {
            return refuse("`[estimate]` blocks come in with the full state set: `filter.states = 9` has none");
        }
        if e.antenna_lever_arm.is_some() && self.extra(ExtraState::AntennaLeverArm) {
            return refuse(
                "`estimate.antenna_lever_arm` and `filter.extra_states` antenna-lever-arm are the same block: keep \
                 one",
            );
        }
        if e.wheel_scale.is_some() && self.extra(ExtraState::OdometerScale) {
            return refuse(
                "`estimate.wheel_scale` and `filter.extra_states` odometer-scale are the same block: keep one",
            );
        }
        for (k, on) in [
            ("wheel_scale", e.wheel_scale.is_some()),
            ("wheel_latency", e.wheel_latency.is_some()),
            ("wheel_lever_arm", e.wheel_lever_arm.is_some()),
        ] {
            if on && !m.wheel_speed {
                return Err(
                    self.bad(format!("`estimate.{k}` needs `measurements.wheel_speed`: nothing else observes it"))
                );
            }
        }
        if e.mounting.is_some() && !(m.nhc || m.wheel_speed) {
            return refuse(
                "`estimate.mounting` needs `measurements.nhc` or `measurements.wheel_speed`: only they observe it",
            );
        }
        if (e.time_offset.is_some() || e.antenna_lever_arm.is_some()) && !(m.position || m.velocity) {
            return refuse("`estimate.time_offset` and `estimate.antenna_lever_arm` need GNSS position or velocity");
        }
        Ok(())
    }
}

/// Resolve `p` against the configuration directory or the data directory.
fn resolve(
    config: &Path,
    base: &Path,
    data_dir: Option<&Path>,
    key: &str,
    p: &Path,
    must_exist: bool,
) -> Result<PathBuf, Error> {
    let s = p.to_string_lossy();
    let out = if let Some(rest) = s.strip_prefix("${GINS_DATA}") {
        let d = data_dir.ok_or_else(|| Error::MissingEnv { config: config.to_path_buf(), key: key.to_string() })?;
        d.join(rest.trim_start_matches(['/', '\\']))
    } else if s.contains("${") {
        return Err(Error::Config {
            file: config.to_path_buf(),
            reason: format!("`{key}` = `{s}`: only ${{GINS_DATA}} at the start of a path is expanded"),
        });
    } else if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    };
    if must_exist && !out.is_file() {
        return Err(Error::MissingFile { config: config.to_path_buf(), key: key.to_string(), path: out });
    }
    Ok(out)
}

impl RunConfig {
    /// Read and check a configuration; `${GINS_DATA}` comes from the environment.
    pub fn from_file(path: &Path) -> Result<Self, Error> {
        let data = std::env::var_os(DATA_ENV).map(PathBuf::from);
        Self::from_file_with_data_dir(path, data)
    }

    /// Read and check a configuration with an explicit data directory for `${GINS_DATA}`.
    pub fn from_file_with_data_dir(path: &Path, data_dir: Option<PathBuf>) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        Self::from_toml_str(&text, path, data_dir.as_deref())
    }

    /// Parse and check configuration text that came from `path` (paths are resolved against its directory).
    pub fn from_toml_str(text: &str, path: &Path, data_dir: Option<&Path>) -> Result<Self, Error> {
        let mut c: RunConfig =
            toml::from_str(text).map_err(|e| Error::Config { file: path.to_path_buf(), reason: e.to_string() })?;
        c.source = path.to_path_buf();
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let r = |key: &str, p: &Path, must: bool| resolve(path, &base, data_dir, key, p, must);
        let i = &mut c.inputs;
        i.imu.path = r("inputs.imu.path", &i.imu.path, true)?;
        if let Some(t) = &i.imu.time_tag {
            i.imu.time_tag = Some(r("inputs.imu.time_tag", t, true)?);
        }
        i.gnss.path = r("inputs.gnss.path", &i.gnss.path, true)?;
        if let Some(f) = &mut i.gnss_velocity {
            f.path = r("inputs.gnss_velocity.path", &f.path, true)?;
        }
        if let Some(f) = &mut i.reference {
            f.path = r("inputs.reference.path", &f.path, true)?;
        }
        if let Some(f) = &mut i.wheel_speed {
            f.path = r("inputs.wheel_speed.path", &f.path, true)?;
        }
        if let Some(f) = &mut i.raw_obs {
            f.path = r("inputs.raw_obs.path", &f.path, true)?;
        }
        c.output.solution = r("output.solution", &c.output.solution, false)?;
        c.check()?;
        Ok(c)
    }

    fn bad(&self, reason: String) -> Error {
        Error::Config { file: self.source.clone(), reason }
    }

    /// Consistency checks beyond the types: finite and positive numbers, the inputs each switch needs.
    fn check(&self) -> Result<(), Error> {
        self.imu.noise.to_si_with(self.imu.preset, self.imu.noise_from_data).map_err(|r| self.bad(r))?;
        if self.imu.noise_from_data
            && let Some(k) = [
                ("gyro_arw_deg_per_sqrt_h", self.imu.noise.gyro_arw_deg_per_sqrt_h),
                ("accel_vrw_mps_per_sqrt_h", self.imu.noise.accel_vrw_mps_per_sqrt_h),
            ]
            .iter()
            .find_map(|(k, v)| v.is_some().then_some(k))
        {
            return Err(self
                .bad(format!("`imu.noise.{k}` and `imu.noise_from_data = true` both give the white noise: keep one")));
        }
        // (key, value, largest magnitude): finite, and within what is physical for the key.
        let r = self.imu.sensor_to_body;
        let mut bounded: Vec<(&str, f64, f64)> = vec![
            ("imu.sensor_to_body.roll_deg", r.roll_deg, 360.0),
            ("imu.sensor_to_body.pitch_deg", r.pitch_deg, 360.0),
            ("imu.sensor_to_body.yaw_deg", r.yaw_deg, 360.0),
            ("imu.time_offset_s", self.imu.time_offset_s, 10.0),
            ("gnss.time_offset_s", self.gnss.time_offset_s, 10.0),
            ("gnss.velocity_latency_s", self.gnss.velocity_latency_s, 10.0),
            ("gnss.min_position_sigma_m", self.gnss.min_position_sigma_m, 100.0),
            ("gnss.position_sigma_scale", self.gnss.position_sigma_scale, 100.0),
        ];
        let lever = gins_nav::MAX_LEVER_ARM_M;
        bounded.extend(self.gnss.antenna_lever_arm_m.iter().map(|v| ("gnss.antenna_lever_arm_m", *v, lever)));
        if let Some(u) = self.inputs.geoid_undulation_m {
            // The geoid is within about 110 m of the ellipsoid everywhere.
            bounded.push(("inputs.geoid_undulation_m", u, 200.0));
        }
        if let Some(h) = self.alignment.initial_heading_deg {
            bounded.push(("alignment.initial_heading_deg", h, 360.0));
        }
        if let Some(w) = &self.wheel {
            bounded.extend(w.lever_arm_m.iter().map(|v| ("wheel.lever_arm_m", *v, lever)));
            bounded.push(("wheel.time_offset_s", w.time_offset_s, 10.0));
        }
        let i = &self.initial;
        for (k, v, max) in [
            ("initial.velocity_ned_mps", i.velocity_ned_mps, 2000.0),
            ("initial.attitude_deg", i.attitude_deg, 360.0),
            ("initial.gyro_bias_deg_per_h", i.gyro_bias_deg_per_h, 36_000.0),
            ("initial.accel_bias_mg", i.accel_bias_mg, 200.0),
        ] {
            bounded.extend(v.iter().flatten().map(|x| (k, *x, max)));
        }
        for (k, v, max) in bounded {
            if !v.is_finite() {
                return Err(self.bad(format!("`{k}` = {v}: must be finite")));
            }
            if v.abs() > max {
                return Err(self.bad(format!("`{k}` = {v}: beyond {max}, not a physical value for this key")));
            }
        }
        if self.gnss.velocity_latency_from_positions && self.gnss.velocity_latency_s != 0.0 {
            return Err(self.bad(
                "`gnss.velocity_latency_s` and `gnss.velocity_latency_from_positions = true` both give the velocity \
                 latency: keep one"
                    .into(),
            ));
        }
        if self.gnss.min_position_sigma_m < 0.0 {
            return Err(self.bad("`gnss.min_position_sigma_m` must be >= 0".into()));
        }
        // Optional values that must be positive (and below a bound) when given.
        let robust = self.filter.robust.unwrap_or(RobustConfig {
            downweight_from_sigma: None,
            reject_from_sigma: None,
            fault_window_s: None,
            adapt_noise: None,
        });
        for (k, o, max) in [
            ("imu.nominal_rate_hz", self.imu.nominal_rate_hz, 10_000.0),
            ("gnss.velocity_sigma_mps", self.gnss.velocity_sigma_mps, 100.0),
            ("gnss.carrier_phase_sigma_m", self.gnss.carrier_phase_sigma_m, 1.0),
            ("gnss.position_sigma_scale", Some(self.gnss.position_sigma_scale), 100.0),
            ("wheel.speed_sigma_mps", self.wheel.map(|w| w.speed_sigma_mps), 10.0),
            ("nhc.lateral_sigma_mps", self.nhc.map(|n| n.lateral_sigma_mps), 10.0),
            ("nhc.vertical_sigma_mps", self.nhc.map(|n| n.vertical_sigma_mps), 10.0),
            ("alignment.initial_heading_sigma_deg", self.alignment.initial_heading_sigma_deg, 180.0),
            ("alignment.min_speed_mps", self.alignment.min_speed_mps, 100.0),
            ("initial.velocity_sigma_mps", self.initial.velocity_sigma_mps, 100.0),
            ("filter.robust.downweight_from_sigma", robust.downweight_from_sigma, 100.0),
            ("filter.robust.reject_from_sigma", robust.reject_from_sigma, 1000.0),
            ("filter.robust.fault_window_s", robust.fault_window_s, 3600.0),
        ] {
            if let Some(v) = o
                && !(v.is_finite() && v > 0.0 && v <= max)
            {
                return Err(self.bad(format!("`{k}` = {v}: must be a number in (0, {max}]")));
            }
        }
        if let Some(s) = self.initial.attitude_sigma_deg
            && s.iter().any(|x| !(x.is_finite() && *x > 0.0 && *x <= 180.0))
        {
            return Err(self.bad(format!("`initial.attitude_sigma_deg` = {s:?}: each must be in (0, 180]")));
        }
        if self.initial.attitude_deg.is_some() != self.initial.attitude_sigma_deg.is_some() {
            return Err(self.bad("`initial.attitude_deg` and `initial.attitude_sigma_deg` go together".into()));
        }
        if self.initial.attitude_deg.is_some() && self.alignment.initial_heading_deg.is_some() {
            return Err(self.bad(
                "`initial.attitude_deg` and `alignment.initial_heading_deg` both give a heading: keep one".into(),
            ));
        }
        if self.extra(ExtraState::GyroScaleMisalignment) && self.filter.states == StateSet::Eighteen {
            return Err(self.bad(
                "`filter.extra_states` has gyro-scale-misalignment, which includes the 18-state z column: use \
                 `states = 15` with it"
                    .into(),
            ));
        }
        // Heights: a file in MSL needs the undulation.
        let heights = [
            ("inputs.gnss.heights", self.inputs.gnss.heights),
            ("inputs.reference.heights", self.inputs.reference.as_ref().and_then(|f| f.heights)),
        ];
        for (k, h) in heights {
            if h == Some(Heights::Msl) && self.inputs.geoid_undulation_m.is_none() {
                return Err(self.bad(format!("`{k}` = \"msl\" needs `inputs.geoid_undulation_m`")));
            }
        }
        let needs_week = matches!(self.inputs.imu.format, ImuFormat::KingstonCsv | ImuFormat::KfGins)
            || matches!(self.inputs.gnss.format, GnssFormat::KingstonBestgpspos | GnssFormat::KfGins);
        if needs_week && self.inputs.gps_week.is_none() {
            return Err(self.bad("the input formats give seconds of week only: set `inputs.gps_week`".into()));
        }
        if matches!(self.inputs.imu.format, ImuFormat::Drive0708Raw | ImuFormat::Siimu01Capture)
            && self.inputs.imu.time_tag.is_none()
        {
            return Err(self.bad(
                "`inputs.imu.format` = \"drive0708-raw\" or \"siimu01-capture\" needs `inputs.imu.time_tag`".into(),
            ));
        }
        let m = &self.measurements;
        if m.double_differences && self.inputs.raw_obs.is_none() {
            return Err(self.bad("`measurements.double_differences` needs `inputs.raw_obs`".into()));
        }
        if m.wheel_speed && (self.inputs.wheel_speed.is_none() || self.wheel.is_none()) {
            return Err(self.bad("`measurements.wheel_speed` needs `inputs.wheel_speed` and `[wheel]`".into()));
        }
        if m.velocity
            && self.inputs.gnss_velocity.is_none()
            && !matches!(self.inputs.gnss.format, GnssFormat::RtklibPos | GnssFormat::KfGins)
        {
            return Err(self.bad(
                "`measurements.velocity` needs `inputs.gnss_velocity` or a GNSS format with velocities (rtklib-pos, \
                 13-column kf-gins)"
                    .into(),
            ));
        }
        if self.extra(ExtraState::OdometerScale) && !m.wheel_speed {
            return Err(
                self.bad("`filter.extra_states` has odometer-scale but `measurements.wheel_speed` is off".into())
            );
        }
        self.check_estimate()
    }

    /// Whether `filter.extra_states` has `e`.
    pub fn extra(&self, e: ExtraState) -> bool {
        self.filter.extra_states.contains(&e)
    }

    fn datum(&self, h: Option<Heights>) -> HeightDatum {
        match h {
            Some(Heights::Msl) => HeightDatum::Msl { undulation_m: self.inputs.geoid_undulation_m.unwrap_or(0.0) },
            _ => HeightDatum::Ellipsoid,
        }
    }

    /// The options the IMU reader needs.
    pub fn imu_read_options(&self) -> ImuReadOptions {
        ImuReadOptions {
            c_sb: self.imu.sensor_to_body.to_c_sb(),
            time_offset_s: self.imu.time_offset_s,
            nominal_dt_s: self.imu.nominal_rate_hz.map(|f| 1.0 / f),
            gps_week: self.inputs.gps_week.unwrap_or(0),
        }
    }

    /// Read the IMU input.
    pub fn read_imu(&self) -> Result<io::ImuData, Error> {
        self.read_imu_with_stats().map(|(d, _)| d)
    }

    /// Read the IMU input, with the decoder's statistics when it is a SiIMU01 capture (frames, repeats,
    /// late and BIT-fail frames dropped, errors).
    pub fn read_imu_with_stats(&self) -> Result<(io::ImuData, Option<io::CaptureStats>), Error> {
        let f = &self.inputs.imu;
        let o = self.imu_read_options();
        let plain = |d: Result<io::ImuData, Error>| d.map(|d| (d, None));
        match f.format {
            ImuFormat::KingstonCsv => plain(io::kingston::read_imu(&f.path, &o)),
            ImuFormat::Drive0708Gpst => plain(io::rtklib::read_drive0708_imu_gpst(&f.path, &o)),
            ImuFormat::Drive0708Raw => {
                let tag = f.time_tag.as_deref().ok_or_else(|| self.bad("no `inputs.imu.time_tag`".into()))?;
                plain(io::rtklib::read_drive0708_imu_raw(&f.path, tag, &o))
            }
            ImuFormat::KfGins => plain(io::kfgins::read_imu(&f.path, &o)),
            ImuFormat::Siimu01Capture => {
                let tag = f.time_tag.as_deref().ok_or_else(|| self.bad("no `inputs.imu.time_tag`".into()))?;
                io::siimu01::read_capture(&f.path, tag, &o).map(|c| (c.imu, Some(c.stats)))
            }
        }
    }

    /// Read the GNSS fixes, time offset applied (heights ellipsoidal).
    pub fn read_gnss(&self) -> Result<Vec<io::GnssFix>, Error> {
        Ok(self.with_gnss_offset(self.read_gnss_file()?))
    }

    /// The GNSS file as read, without the time offset.
    fn read_gnss_file(&self) -> Result<Vec<io::GnssFix>, Error> {
        let f = &self.inputs.gnss;
        let d = self.datum(f.heights);
        let week = self.inputs.gps_week.unwrap_or(0);
        Ok(match f.format {
            GnssFormat::KingstonBestgpspos => io::kingston::read_bestgpspos(&f.path, week, d)?,
            GnssFormat::RtklibPos => io::rtklib::read_pos(&f.path, d)?,
            GnssFormat::KfGins => io::kfgins::read_gnss(&f.path, week, d)?,
        })
    }

    fn with_gnss_offset(&self, mut v: Vec<io::GnssFix>) -> Vec<io::GnssFix> {
        for x in &mut v {
            x.time = x.time.add_seconds(self.gnss.time_offset_s);
        }
        v
    }

    /// [`RunConfig::read_gnss`] and [`RunConfig::read_reference`] together: when both name the same RTKLIB
    /// `.pos` file with the same height datum (a receiver solution that is its own reference, as on
    /// drive_0708), the file is read and checked once (the reference without the GNSS time offset).
    pub fn read_gnss_and_reference(&self) -> Result<(Vec<io::GnssFix>, Option<Vec<io::ReferencePoint>>), Error> {
        let (g, r) = (&self.inputs.gnss, &self.inputs.reference);
        if let Some(r) = r
            && g.format == GnssFormat::RtklibPos
            && r.format == ReferenceFormat::RtklibPos
            && g.path == r.path
            && self.datum(g.heights) == self.datum(r.heights)
        {
            let fixes = self.read_gnss_file()?;
            let reference = rtklib_reference(&fixes);
            return Ok((self.with_gnss_offset(fixes), Some(reference)));
        }
        Ok((self.read_gnss()?, self.read_reference()?))
    }

    /// Read the separate GNSS velocities, if configured (time offset applied).
    pub fn read_gnss_velocity(&self) -> Result<Option<Vec<io::VelocityFix>>, Error> {
        let Some(f) = &self.inputs.gnss_velocity else { return Ok(None) };
        let mut v = match f.format {
            GnssVelocityFormat::KingstonBestgpsvel => {
                io::kingston::read_bestgpsvel(&f.path, self.inputs.gps_week.unwrap_or(0))?
            }
        };
        for x in &mut v {
            x.time = x.time.add_seconds(self.gnss.time_offset_s);
        }
        Ok(Some(v))
    }

    /// Read the reference, if configured. An RTKLIB reference has no attitude: its Euler angles are NaN.
    pub fn read_reference(&self) -> Result<Option<Vec<io::ReferencePoint>>, Error> {
        let Some(f) = &self.inputs.reference else { return Ok(None) };
        let week = self.inputs.gps_week.unwrap_or(0);
        Ok(Some(match f.format {
            ReferenceFormat::KingstonInspva => io::kingston::read_inspva(&f.path, week)?,
            ReferenceFormat::KfGinsNav => io::kfgins::read_nav(&f.path, week)?,
            ReferenceFormat::RtklibPos => rtklib_reference(&io::rtklib::read_pos(&f.path, self.datum(f.heights))?),
        }))
    }

    /// Read the wheel speeds, if configured (wheel time offset applied).
    pub fn read_wheel_speed(&self) -> Result<Option<Vec<io::OdometerSpeed>>, Error> {
        let Some(f) = &self.inputs.wheel_speed else { return Ok(None) };
        let mut v = match f.format {
            WheelFormat::KingstonObd => io::kingston::read_obd_speed(&f.path, self.inputs.gps_week.unwrap_or(0))?,
        };
        let dt = self.wheel.map_or(0.0, |w| w.time_offset_s);
        for x in &mut v {
            x.time = x.time.add_seconds(dt);
        }
        Ok(Some(v))
    }

    /// Read the raw observations, if configured (GNSS time offset applied).
    pub fn read_raw_obs(&self) -> Result<Option<Vec<io::kingston::ObsEpoch>>, Error> {
        let Some(f) = &self.inputs.raw_obs else { return Ok(None) };
        let mut v = match f.format {
            RawObsFormat::KingstonRawObs => io::kingston::read_raw_obs(&f.path)?,
        };
        for x in &mut v {
            x.time = x.time.add_seconds(self.gnss.time_offset_s);
        }
        Ok(Some(v))
    }
}

/// An RTKLIB solution as a reference: no attitude (NaN Euler angles), NaN velocity where the file has none.
fn rtklib_reference(fixes: &[io::GnssFix]) -> Vec<io::ReferencePoint> {
    fixes
        .iter()
        .map(|g| io::ReferencePoint {
            time: g.time,
            position: g.position,
            vel_ned_mps: g.vel_ned_mps.unwrap_or(Vector3::repeat(f64::NAN)),
            euler: ins_core::Euler::new(f64::NAN, f64::NAN, f64::NAN),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A complete configuration without a preset (every noise key given): the base every case spoils.
    const TEXT: &str = r#"
[inputs]
gps_week = 2200
imu = { path = "imu.txt", format = "kf-gins" }
gnss = { path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }
[imu]
sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
[imu.noise]
gyro_arw_deg_per_sqrt_h = 0.3
accel_vrw_mps_per_sqrt_h = 0.1
gyro_bias_instability_deg_per_h = 1.0
gyro_bias_tau_s = 3600.0
accel_bias_instability_mg = 0.1
accel_bias_tau_s = 3600.0
initial_gyro_bias_sigma_deg_per_h = 10.0
initial_accel_bias_sigma_mg = 1.0
[gnss]
antenna_lever_arm_m = [0.1, 0.0, -1.0]
[filter]
states = 15
[measurements]
position = true
[alignment]
mode = "nine-first"
[output]
solution = "out/solution.csv"
"#;

    /// A directory of its own per test (the tests run in parallel threads) holding empty input files.
    fn dir(test: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gins-eval-config-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        for f in ["imu.txt", "gnss.txt", "raw.csv"] {
            std::fs::write(d.join(f), "").unwrap();
        }
        d
    }

    fn parse(test: &str, text: &str) -> Result<RunConfig, Error> {
        RunConfig::from_toml_str(text, &dir(test).join("run.toml"), None)
    }

    /// The message of the error a spoiled configuration gives.
    fn refused(test: &str, from: &str, to: &str) -> String {
        assert!(TEXT.contains(from), "the base has `{from}`");
        match parse(test, &TEXT.replacen(from, to, 1)) {
            Ok(_) => panic!("`{to}` accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn the_base_parses_and_resolves_paths_against_its_directory() {
        let c = parse("base", TEXT).unwrap();
        let d = dir("base");
        assert_eq!(c.inputs.imu.path, d.join("imu.txt"));
        assert_eq!(c.output.solution, d.join("out/solution.csv"));
        assert_eq!(c.source, d.join("run.toml"));
        assert_eq!(c.gnss.antenna_lever_arm_m, [0.1, 0.0, -1.0]);
        assert_eq!(c.filter.states, StateSet::Fifteen);
    }

    #[test]
    fn velocity_needs_a_source_that_can_carry_it() {
        // A KF-GINS GNSS file may carry velocities (its 13-column form; a 7-column file asked for velocity
        // is refused when loaded, naming the file); a Kingston BESTGPSPOS file never does.
        let with_velocity = TEXT.replacen("position = true", "position = true\nvelocity = true", 1);
        assert!(parse("velocity-kf", &with_velocity).is_ok());
        let kingston =
            with_velocity.replacen("format = \"kf-gins\", heights", "format = \"kingston-bestgpspos\", heights", 1);
        let e = parse("velocity-kingston", &kingston).unwrap_err().to_string();
        assert!(e.contains("inputs.gnss_velocity"), "{e}");
    }

    #[test]
    fn unknown_and_out_of_range_keys_are_named() {
        let t = "named";
        for (from, to, key) in [
            ("states = 15", "state = 15", "state"),
            ("states = 15", "states = 12", "states = 12"),
            ("gyro_arw_deg_per_sqrt_h = 0.3", "gyro_arw_deg_per_sqrt_h = 1e300", "imu.noise.gyro_arw_deg_per_sqrt_h"),
            ("gyro_bias_tau_s = 3600.0", "gyro_bias_tau_s = 1e-300", "imu.noise.gyro_bias_tau_s"),
            ("accel_vrw_mps_per_sqrt_h = 0.1\n", "", "imu.noise.accel_vrw_mps_per_sqrt_h"),
            ("[0.1, 0.0, -1.0]", "[0.1, 0.0, -1.0, 2.0]", "exactly 3 numbers"),
            ("[0.1, 0.0, -1.0]", "[0.1, 150.0, -1.0]", "gnss.antenna_lever_arm_m"),
            ("gps_week = 2200", "gps_week = 2200\ngeoid_undulation_m = 1e9", "inputs.geoid_undulation_m"),
            ("heights = \"ellipsoid\"", "heights = \"msl\"", "inputs.geoid_undulation_m"),
            ("gps_week = 2200\n", "", "inputs.gps_week"),
            ("position = true", "position = true\ndouble_differences = true", "inputs.raw_obs"),
            ("mode = \"nine-first\"", "mode = \"gnss-velocity-heading\"", "gnss-velocity-heading"),
            ("[gnss]", "[gnss]\nantena_offset_m = 1.0", "antena_offset_m"),
            ("imu.txt", "nothing-here.txt", "inputs.imu.path"),
            ("imu.txt", "${HOME}/imu.txt", "inputs.imu.path"),
        ] {
            let e = refused(t, from, to);
            assert!(e.contains(key), "`{to}`: the error does not name `{key}`: {e}");
        }
    }

    #[test]
    fn a_missing_input_names_the_key_and_the_resolved_path() {
        let e = parse("missing", &TEXT.replace("gnss.txt", "no/such.txt")).unwrap_err();
        match e {
            Error::MissingFile { key, path, .. } => {
                assert_eq!(key, "inputs.gnss.path");
                assert_eq!(path, dir("missing").join("no/such.txt"));
            }
            other => panic!("expected a missing-file error, got {other}"),
        }
        // `${GINS_DATA}` with no data directory: the key is named, not an empty path tried.
        let e = parse("missing", &TEXT.replace("\"imu.txt\"", "\"${GINS_DATA}/imu.txt\"")).unwrap_err();
        assert!(matches!(&e, Error::MissingEnv { key, .. } if key == "inputs.imu.path"), "{e}");
        let with_data = RunConfig::from_toml_str(
            &TEXT.replace("\"imu.txt\"", "\"${GINS_DATA}/imu.txt\""),
            &PathBuf::from("/nonexistent/run.toml"),
            Some(&dir("missing")),
        );
        let e = with_data.unwrap_err().to_string();
        assert!(e.contains("inputs.gnss.path"), "{e}");
    }

    #[test]
    fn noise_converts_to_si_and_a_preset_fills_only_what_is_not_given() {
        let c = parse("si", TEXT).unwrap();
        let si = c.imu.noise.to_si(None).unwrap();
        let deg = std::f64::consts::PI / 180.0;
        // 1 / sqrt(h) = 1/60 / sqrt(s); deg/h = deg / 3600 s; 1 mg = 9.80665e-3 m/s^2.
        approx::assert_relative_eq!(si.gyro_arw_rad_per_sqrt_s.x, 0.3 * deg / 60.0, max_relative = 1e-12);
        approx::assert_relative_eq!(si.accel_vrw_mps_per_sqrt_s.x, 0.1 / 60.0, max_relative = 1e-12);
        approx::assert_relative_eq!(si.initial_gyro_bias_sigma_radps, 10.0 * deg / 3600.0, max_relative = 1e-12);
        approx::assert_relative_eq!(si.accel_bias_sigma_mps2.x, 0.1 * 9.80665e-3, max_relative = 1e-12);
        assert_eq!(si.initial_gyro_z_column_sigma, None);
        // With a preset, a given key wins and the others are the preset's.
        let preset = c.imu.noise.to_si(Some(ImuPreset::Siimu01)).unwrap();
        assert_eq!(preset.gyro_arw_rad_per_sqrt_s, si.gyro_arw_rad_per_sqrt_s);
        approx::assert_relative_eq!(preset.initial_gyro_z_column_sigma.unwrap(), 1500e-6, max_relative = 1e-12);
        let only_preset = ImuNoise::default().to_si(Some(ImuPreset::Hg1700)).unwrap();
        let hg = ins_core::ImuSpec::hg1700();
        approx::assert_relative_eq!(
            only_preset.gyro_arw_rad_per_sqrt_s.x,
            hg.gyro.arw_rad_per_rts.x,
            max_relative = 1e-12
        );
        approx::assert_relative_eq!(
            only_preset.initial_accel_bias_sigma_mps2,
            hg.accel.turn_on_bias_mps2,
            max_relative = 1e-12
        );
        // Without a preset a missing key is named, with the way out.
        let e = ImuNoise::default().to_si(None).unwrap_err();
        assert!(e.contains("imu.noise.gyro_arw_deg_per_sqrt_h") && e.contains("imu.preset"), "{e}");
    }

    #[test]
    fn sigmas_scale_then_floor() {
        let mut g = parse("sigma", TEXT).unwrap().gnss;
        g.position_sigma_scale = 2.0;
        g.min_position_sigma_m = 0.05;
        let s = g.effective_sigma_ned_m(&Vector3::new(0.01, 0.03, 1.0));
        assert_eq!(s, Vector3::new(0.05, 0.06, 2.0));
    }
}
