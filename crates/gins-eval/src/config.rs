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
//! `configs/kingston.toml` and `configs/drive_0708.toml` in the repository are complete, commented examples.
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
//! mode = "gnss-velocity-heading"
//! [output]
//! solution = "out/solution.csv"
//! "#;
//! let path = dir.join("run.toml");
//! std::fs::write(&path, text)?;
//! let cfg = RunConfig::from_file_with_data_dir(&path, None)?;
//! assert_eq!(cfg.inputs.imu.format, ImuFormat::KfGins);
//! assert_eq!(cfg.alignment.mode, AlignmentMode::GnssVelocityHeading);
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
    /// The filter's state set.
    pub filter: FilterConfig,
    /// Which measurement models run.
    pub measurements: Measurements,
    /// How the navigator aligns.
    pub alignment: AlignmentConfig,
    /// Where the solution goes.
    pub output: OutputConfig,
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
    /// The noise and error model.
    pub noise: ImuNoise,
}

/// The IMU noise and error model, in datasheet units (the names say which).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuNoise {
    /// Gyro angle random walk, deg/sqrt(h).
    pub gyro_arw_deg_per_sqrt_h: f64,
    /// Accelerometer velocity random walk, (m/s)/sqrt(h).
    pub accel_vrw_mps_per_sqrt_h: f64,
    /// Gyro bias instability (1-sigma of the Gauss-Markov bias), deg/h.
    pub gyro_bias_instability_deg_per_h: f64,
    /// Correlation time of the gyro bias, s.
    pub gyro_bias_tau_s: f64,
    /// Accelerometer bias instability (1-sigma of the Gauss-Markov bias), milli-g (1 mg = 9.80665e-3 m/s^2).
    pub accel_bias_instability_mg: f64,
    /// Correlation time of the accelerometer bias, s.
    pub accel_bias_tau_s: f64,
    /// Prior 1-sigma of the gyro bias when its states come in, deg/h.
    pub initial_gyro_bias_sigma_deg_per_h: f64,
    /// Prior 1-sigma of the accelerometer bias, mg.
    pub initial_accel_bias_sigma_mg: f64,
    /// Prior 1-sigma of the z column of the gyro error matrix (z scale factor, x/y non-orthogonality to z) for
    /// the 18-state filter, ppm (1e-6, as a fraction or as radians).
    #[serde(default)]
    pub initial_gyro_z_column_sigma_ppm: Option<f64>,
}

/// [`ImuNoise`] in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoiseSi {
    /// Gyro angle random walk, rad/sqrt(s) (the square root of the rate-noise PSD, rad^2/s).
    pub gyro_arw_rad_per_sqrt_s: f64,
    /// Accelerometer velocity random walk, (m/s)/sqrt(s).
    pub accel_vrw_mps_per_sqrt_s: f64,
    /// Gyro bias 1-sigma, rad/s.
    pub gyro_bias_sigma_radps: f64,
    /// Gyro bias correlation time, s.
    pub gyro_bias_tau_s: f64,
    /// Accelerometer bias 1-sigma, m/s^2.
    pub accel_bias_sigma_mps2: f64,
    /// Accelerometer bias correlation time, s.
    pub accel_bias_tau_s: f64,
    /// Prior gyro bias 1-sigma, rad/s.
    pub initial_gyro_bias_sigma_radps: f64,
    /// Prior accelerometer bias 1-sigma, m/s^2.
    pub initial_accel_bias_sigma_mps2: f64,
    /// Prior 1-sigma of the gyro z column (dimensionless), if given.
    pub initial_gyro_z_column_sigma: Option<f64>,
}

/// m/s^2 per milli-g.
pub const MPS2_PER_MG: f64 = 9.80665e-3;

impl ImuNoise {
    /// The same model in SI: deg -> rad, h -> s (`1/sqrt(h) = 1/60 /sqrt(s)`), mg -> m/s^2, ppm -> 1.
    pub fn to_si(&self) -> ImuNoiseSi {
        let deg = core::f64::consts::PI / 180.0;
        ImuNoiseSi {
            gyro_arw_rad_per_sqrt_s: self.gyro_arw_deg_per_sqrt_h * deg / 60.0,
            accel_vrw_mps_per_sqrt_s: self.accel_vrw_mps_per_sqrt_h / 60.0,
            gyro_bias_sigma_radps: self.gyro_bias_instability_deg_per_h * deg / 3600.0,
            gyro_bias_tau_s: self.gyro_bias_tau_s,
            accel_bias_sigma_mps2: self.accel_bias_instability_mg * MPS2_PER_MG,
            accel_bias_tau_s: self.accel_bias_tau_s,
            initial_gyro_bias_sigma_radps: self.initial_gyro_bias_sigma_deg_per_h * deg / 3600.0,
            initial_accel_bias_sigma_mps2: self.initial_accel_bias_sigma_mg * MPS2_PER_MG,
            initial_gyro_z_column_sigma: self.initial_gyro_z_column_sigma_ppm.map(|p| p * 1e-6),
        }
    }
}

/// The GNSS antenna and timing.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssConfig {
    /// Antenna phase centre from the IMU (body origin), body FRD, m.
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
    /// Carrier-phase sigma floor at the zenith for the double differences, m (scaled by 1 / sin(elevation);
    /// default 0.003 m).
    #[serde(default)]
    pub carrier_phase_sigma_m: Option<f64>,
}

fn one() -> f64 {
    1.0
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

/// Every input of a run, read.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInputs {
    /// IMU samples (body frame, time offset applied) and the gaps found.
    pub imu: io::ImuData,
    /// GNSS fixes (ellipsoidal heights, GNSS time offset applied).
    pub gnss: Vec<io::GnssFix>,
    /// Separate GNSS velocities, if configured.
    pub gnss_velocity: Option<Vec<io::VelocityFix>>,
    /// The reference, if configured.
    pub reference: Option<Vec<io::ReferencePoint>>,
    /// Wheel speeds, if configured.
    pub wheel_speed: Option<Vec<io::OdometerSpeed>>,
    /// Raw observations, if configured.
    pub raw_obs: Option<Vec<io::kingston::ObsEpoch>>,
}

/// The wheel pickoff.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    /// The wheel contact point (or the axle centre) from the IMU, body FRD, m.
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
}

impl StateSet {
    /// Its dimension.
    pub fn dimension(self) -> usize {
        match self {
            StateSet::Nine => 9,
            StateSet::Fifteen => 15,
            StateSet::Eighteen => 18,
        }
    }
}

impl<'de> Deserialize<'de> for StateSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match u32::deserialize(d)? {
            9 => Ok(StateSet::Nine),
            15 => Ok(StateSet::Fifteen),
            18 => Ok(StateSet::Eighteen),
            n => Err(serde::de::Error::custom(format!("states = {n}: expected 9, 15 or 18"))),
        }
    }
}

/// The filter.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterConfig {
    /// The base state set (9, 15 or 18) once aligned.
    pub states: StateSet,
    /// More blocks.
    #[serde(default)]
    pub extra_states: Vec<ExtraState>,
    /// Chi-square gate on the normalised innovation squared of a measurement (default: the navigator's).
    #[serde(default)]
    pub gate_chi2: Option<f64>,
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
    /// Heading from the GNSS velocity as soon as the speed allows, then the full set.
    GnssVelocityHeading,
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
    /// 1-sigma of that starting heading, deg.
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
        let n = &self.imu.noise;
        let positive = [
            ("imu.noise.gyro_arw_deg_per_sqrt_h", n.gyro_arw_deg_per_sqrt_h),
            ("imu.noise.accel_vrw_mps_per_sqrt_h", n.accel_vrw_mps_per_sqrt_h),
            ("imu.noise.gyro_bias_instability_deg_per_h", n.gyro_bias_instability_deg_per_h),
            ("imu.noise.gyro_bias_tau_s", n.gyro_bias_tau_s),
            ("imu.noise.accel_bias_instability_mg", n.accel_bias_instability_mg),
            ("imu.noise.accel_bias_tau_s", n.accel_bias_tau_s),
            ("imu.noise.initial_gyro_bias_sigma_deg_per_h", n.initial_gyro_bias_sigma_deg_per_h),
            ("imu.noise.initial_accel_bias_sigma_mg", n.initial_accel_bias_sigma_mg),
            ("gnss.position_sigma_scale", self.gnss.position_sigma_scale),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(self.bad(format!("`{k}` = {v}: must be a finite number > 0")));
            }
        }
        let r = self.imu.sensor_to_body;
        let mut finite = vec![
            ("imu.sensor_to_body.roll_deg", r.roll_deg),
            ("imu.sensor_to_body.pitch_deg", r.pitch_deg),
            ("imu.sensor_to_body.yaw_deg", r.yaw_deg),
            ("imu.time_offset_s", self.imu.time_offset_s),
            ("gnss.time_offset_s", self.gnss.time_offset_s),
            ("gnss.min_position_sigma_m", self.gnss.min_position_sigma_m),
        ];
        finite.extend(self.gnss.antenna_lever_arm_m.iter().map(|v| ("gnss.antenna_lever_arm_m", *v)));
        if let Some(u) = self.inputs.geoid_undulation_m {
            finite.push(("inputs.geoid_undulation_m", u));
        }
        if let Some(h) = self.alignment.initial_heading_deg {
            finite.push(("alignment.initial_heading_deg", h));
        }
        if let Some(w) = &self.wheel {
            finite.extend(w.lever_arm_m.iter().map(|v| ("wheel.lever_arm_m", *v)));
            finite.push(("wheel.time_offset_s", w.time_offset_s));
            if !(w.speed_sigma_mps.is_finite() && w.speed_sigma_mps > 0.0) {
                return Err(self.bad(format!("`wheel.speed_sigma_mps` = {}: must be > 0", w.speed_sigma_mps)));
            }
        }
        for (k, v) in finite {
            if !v.is_finite() {
                return Err(self.bad(format!("`{k}` = {v}: must be finite")));
            }
        }
        let wheel_offset_s = self.wheel.map_or(0.0, |w| w.time_offset_s);
        if [self.imu.time_offset_s, self.gnss.time_offset_s, wheel_offset_s].iter().any(|o| o.abs() > 10.0) {
            return Err(self.bad("time offsets over 10 s are not offsets but wrong files".into()));
        }
        for (k, o) in [
            ("imu.nominal_rate_hz", self.imu.nominal_rate_hz),
            ("imu.noise.initial_gyro_z_column_sigma_ppm", n.initial_gyro_z_column_sigma_ppm),
            ("gnss.velocity_sigma_mps", self.gnss.velocity_sigma_mps),
            ("gnss.carrier_phase_sigma_m", self.gnss.carrier_phase_sigma_m),
            ("filter.gate_chi2", self.filter.gate_chi2),
            ("alignment.initial_heading_sigma_deg", self.alignment.initial_heading_sigma_deg),
            ("alignment.min_speed_mps", self.alignment.min_speed_mps),
        ] {
            if let Some(v) = o {
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.bad(format!("`{k}` = {v}: must be a finite number > 0")));
                }
            }
        }
        if self.gnss.min_position_sigma_m < 0.0 {
            return Err(self.bad("`gnss.min_position_sigma_m` must be >= 0".into()));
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
            && !matches!(self.inputs.gnss.format, GnssFormat::RtklibPos)
        {
            return Err(self.bad(
                "`measurements.velocity` needs `inputs.gnss_velocity` or a GNSS format with velocities (rtklib-pos)"
                    .into(),
            ));
        }
        if self.extra(ExtraState::OdometerScale) && !m.wheel_speed {
            return Err(
                self.bad("`filter.extra_states` has odometer-scale but `measurements.wheel_speed` is off".into())
            );
        }
        Ok(())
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

    /// Read every configured input, the IMU and the raw observations (the two large files) in parallel with the
    /// rest.
    pub fn read_inputs(&self) -> Result<RunInputs, Error> {
        let ((imu, raw_obs), (gnss, (gnss_velocity, (reference, wheel_speed)))) = rayon::join(
            || rayon::join(|| self.read_imu(), || self.read_raw_obs()),
            || {
                rayon::join(
                    || self.read_gnss(),
                    || {
                        rayon::join(
                            || self.read_gnss_velocity(),
                            || rayon::join(|| self.read_reference(), || self.read_wheel_speed()),
                        )
                    },
                )
            },
        );
        Ok(RunInputs {
            imu: imu?,
            gnss: gnss?,
            gnss_velocity: gnss_velocity?,
            reference: reference?,
            wheel_speed: wheel_speed?,
            raw_obs: raw_obs?,
        })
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
        let f = &self.inputs.imu;
        let o = self.imu_read_options();
        match f.format {
            ImuFormat::KingstonCsv => io::kingston::read_imu(&f.path, &o),
            ImuFormat::Drive0708Gpst => io::rtklib::read_drive0708_imu_gpst(&f.path, &o),
            ImuFormat::Drive0708Raw => {
                let tag = f.time_tag.as_deref().ok_or_else(|| self.bad("no `inputs.imu.time_tag`".into()))?;
                io::rtklib::read_drive0708_imu_raw(&f.path, tag, &o)
            }
            ImuFormat::KfGins => io::kfgins::read_imu(&f.path, &o),
            ImuFormat::Siimu01Capture => {
                let tag = f.time_tag.as_deref().ok_or_else(|| self.bad("no `inputs.imu.time_tag`".into()))?;
                io::siimu01::read_capture(&f.path, tag, &o).map(|c| c.imu)
            }
        }
    }

    /// Read the GNSS fixes, time offset applied (heights ellipsoidal).
    pub fn read_gnss(&self) -> Result<Vec<io::GnssFix>, Error> {
        let f = &self.inputs.gnss;
        let d = self.datum(f.heights);
        let week = self.inputs.gps_week.unwrap_or(0);
        let mut v = match f.format {
            GnssFormat::KingstonBestgpspos => io::kingston::read_bestgpspos(&f.path, week, d)?,
            GnssFormat::RtklibPos => io::rtklib::read_pos(&f.path, d)?,
            GnssFormat::KfGins => io::kfgins::read_gnss(&f.path, week, d)?,
        };
        for x in &mut v {
            x.time = x.time.add_seconds(self.gnss.time_offset_s);
        }
        Ok(v)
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
            ReferenceFormat::RtklibPos => io::rtklib::read_pos(&f.path, self.datum(f.heights))?
                .into_iter()
                .map(|g| io::ReferencePoint {
                    time: g.time,
                    position: g.position,
                    vel_ned_mps: g.vel_ned_mps.unwrap_or(Vector3::repeat(f64::NAN)),
                    euler: ins_core::Euler::new(f64::NAN, f64::NAN, f64::NAN),
                })
                .collect(),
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
