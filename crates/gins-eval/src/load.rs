//! From a run configuration to a [`Recording`] and a [`NavConfig`]: the readers' output in the navigator's
//! conventions, and the configuration's noise model in the filter's.

use std::sync::Arc;

use gnss_obs::PhaseSign;
use gnss_obs::tdcp::{ObsEpoch, SatObs, SatStateEpoch};
use ins_core::{GpsTime, ImuSample};
use ins_kf::{ErrorModel, StateSet as KfStateSet, TriadModel};
use ins_sim::inject::InjectionReport;

use crate::config::{self, AlignmentMode as CfgAlign, ExtraState, RunConfig, StateSet};
use crate::noise;
use gins_io::{self as io, Error};
use gins_nav::{AlignmentMode, HeadingInit, ImuNoise, InitialState, NavConfig};
use gins_nav::{Policy, Recording, ReferencePointKind};
use ins_core::Euler;
use nalgebra::Vector3;

/// GPS L1 carrier wavelength, m (c / 1575.42 MHz).
pub const L1_WAVELENGTH_M: f64 = gnss_obs::SPEED_OF_LIGHT_MPS / 1_575.42e6;

/// Everything a run needs.
#[derive(Clone, Debug)]
pub struct LoadedRun {
    /// The configuration it came from.
    pub config: RunConfig,
    /// The inputs.
    pub recording: Recording,
    /// The navigator settings.
    pub nav: NavConfig,
    /// Which measurements the full run uses.
    pub policy: Policy,
    /// IMU gaps the reader found (start time, length s).
    pub imu_gaps: Vec<(GpsTime, f64)>,
    /// What `[imu.inject]` injected into the IMU samples (None without it).
    pub injection: Option<InjectionReport>,
    /// A SiIMU01 capture's decoder statistics (what was dropped and why).
    pub capture: Option<io::CaptureStats>,
    /// The GNSS velocity latency measured from the fixes (`gnss.velocity_latency_from_positions = true`),
    /// which [`LoadedRun::nav`] uses.
    pub velocity_latency: Option<crate::calibration::VelocityLatency>,
    /// The IMU time offset measured from the turns (`estimate.time_offset.initial_from_turns = true`), the
    /// estimate's start in [`LoadedRun::nav`].
    pub turn_time_offset: Option<crate::calibration::TurnTimeOffset>,
}

/// Apply the configuration's `[imu.inject]` to body-frame samples: the samples with the preset's errors
/// (seeded) and what was injected; the samples unchanged and `None` without the table. An injected
/// sample the mechanization would refuse is an error naming the key, the quantity and the value.
pub fn inject_imu(c: &RunConfig, samples: Vec<ImuSample>) -> Result<(Vec<ImuSample>, Option<InjectionReport>), Error> {
    let Some(inj) = c.imu.inject else { return Ok((samples, None)) };
    let out = ins_sim::inject::inject(&samples, &inj.preset.spec(), inj.seed).map_err(|e| Error::Config {
        file: c.source.clone(),
        reason: format!("`imu.inject` (preset {:?}, seed {}): {e}", inj.preset, inj.seed),
    })?;
    Ok((out.samples, Some(out.report)))
}

/// The navigator settings a configuration describes. Every value comes from the configuration (or its
/// `imu.preset`); what a configuration cannot say (alignment thresholds, detector settings) is the
/// navigator's documented algorithm default, not a sensor's figure. Errors name the key.
pub fn nav_config(c: &RunConfig) -> Result<NavConfig, Error> {
    if c.imu.noise_from_data {
        return Err(Error::Config {
            file: c.source.clone(),
            reason: "`imu.noise_from_data = true` needs the recording: load it with `load::load`".into(),
        });
    }
    nav_config_with(c, None)
}

/// [`nav_config`] with the noise measured on the recording (`imu.noise_from_data`): white noise per axis,
/// and the bias instability per axis where its Allan curve reaches a floor (the configured one elsewhere,
/// with the configured correlation time).
fn nav_config_with(c: &RunConfig, measured: Option<&noise::NoiseEstimate>) -> Result<NavConfig, Error> {
    let bad = |reason: String| Error::Config { file: c.source.clone(), reason };
    let mut si = c.imu.noise.to_si_with(c.imu.preset, measured.is_some()).map_err(bad)?;
    if let Some(m) = measured {
        si.gyro_arw_rad_per_sqrt_s = m.arw_rad_per_sqrt_s();
        si.accel_vrw_mps_per_sqrt_s = m.vrw_mps_per_sqrt_s();
        for (k, b) in m.gyro_bias_instability_radps().into_iter().enumerate() {
            si.gyro_bias_sigma_radps[k] = b.unwrap_or(si.gyro_bias_sigma_radps[k]);
        }
        for (k, b) in m.accel_bias_instability_mps2().into_iter().enumerate() {
            si.accel_bias_sigma_mps2[k] = b.unwrap_or(si.accel_bias_sigma_mps2[k]);
        }
    }
    let BlockPriors { gyro_z_column: z_col, gyro_scale: g_scale, accel_scale: a_scale } =
        block_priors_of(c, &si, c.filter.states)?;
    let d = std::f64::consts::PI / 180.0;
    // Turn-on bias as the prior of a random walk whose PSD is the Gauss-Markov instability's
    // (2 sigma^2 / tau): a decaying Gauss-Markov state would forget the turn-on uncertainty it cannot
    // observe yet and make the filter overconfident.
    // Per body axis: white noise and instability as the file (or preset) gives them.
    let gm_psd = |sigma: &Vector3<f64>, tau_s: f64| sigma.map(|s| 2.0 * s * s / tau_s);
    let imu = ImuNoise {
        gyro_arw_rad_per_sqrt_s: si.gyro_arw_rad_per_sqrt_s,
        accel_vrw_mps_per_sqrt_s: si.accel_vrw_mps_per_sqrt_s,
        gyro_bias: TriadModel::random_walk(
            Vector3::repeat(si.initial_gyro_bias_sigma_radps),
            gm_psd(&si.gyro_bias_sigma_radps, si.gyro_bias_tau_s),
        ),
        accel_bias: TriadModel::random_walk(
            Vector3::repeat(si.initial_accel_bias_sigma_mps2),
            gm_psd(&si.accel_bias_sigma_mps2, si.accel_bias_tau_s),
        ),
        gyro_z_column: ErrorModel::random_constant(z_col),
        gyro_scale: ErrorModel::random_constant(g_scale),
        accel_scale: ErrorModel::random_constant(a_scale),
    };
    let mut n = NavConfig::new(imu);
    n.state_set = match c.filter.states {
        StateSet::Nine => KfStateSet::Nav9,
        StateSet::Fifteen => KfStateSet::Bias15,
        StateSet::Eighteen => KfStateSet::ZColumn18,
        StateSet::TwentyOne => KfStateSet::Scale21,
    };
    // Extra blocks. Odometer scale: 2 % prior (a tyre's radius changes by about that with pressure and
    // wear) and a slow random walk; lever arm: 0.5 m prior (a lever arm measured with a tape is better);
    // scale/misalignment matrices: the gyro and accelerometer scale-factor priors.
    n.odometer_scale = c.extra(ExtraState::OdometerScale).then(|| ErrorModel::random_walk(0.02, 1e-8));
    n.lever_arm_state = c.extra(ExtraState::AntennaLeverArm).then(|| ErrorModel::random_constant(0.5));
    n.gyro_matrix_state = c.extra(ExtraState::GyroScaleMisalignment).then_some(ErrorModel::random_constant(g_scale));
    n.accel_matrix_state = c.extra(ExtraState::AccelScaleMisalignment).then_some(ErrorModel::random_constant(a_scale));
    if matches!(c.filter.states, StateSet::TwentyOne)
        && (n.gyro_matrix_state.is_some() || n.accel_matrix_state.is_some())
    {
        return Err(bad(
            "`states = 21` has the scale factors already: no scale-misalignment extra states with it".into()
        ));
    }
    apply_estimate(&c.estimate, &mut n);
    n.antenna_lever_b_m = c.gnss.antenna_lever_arm_b_m();
    if let Some(w) = &c.wheel {
        n.wheel_lever_b_m = w.lever_arm_b_m();
        n.wheel_sigma_mps = w.speed_sigma_mps;
    }
    if let Some(r) = c.filter.robust {
        n.robust.downweight_from = r.downweight_from_sigma.unwrap_or(n.robust.downweight_from);
        n.robust.reject_from = r.reject_from_sigma.unwrap_or(n.robust.reject_from);
        n.robust.fault_window_s = r.fault_window_s.unwrap_or(n.robust.fault_window_s);
        n.robust.adapt_noise = r.adapt_noise.unwrap_or(n.robust.adapt_noise);
    }
    n.position_sigma_floor_m = c.gnss.min_position_sigma_m.max(1e-3);
    n.position_sigma_scale = c.gnss.position_sigma_scale;
    n.use_gnss_velocity = c.measurements.velocity;
    // Measured from the fixes instead where `gnss.velocity_latency_from_positions` (by `load`).
    n.velocity_latency_s = c.gnss.velocity_latency_s;
    if let Some(h) = c.nhc {
        n.nhc_sigma_mps = h.lateral_sigma_mps;
        n.nhc_vertical_sigma_mps = Some(h.vertical_sigma_mps);
    }
    n.zupt_sigma_mps = c.measurements.zupt.then_some(0.02);
    let min_speed = c.alignment.min_speed_mps.unwrap_or(3.0);
    let sigma = c.alignment.initial_heading_sigma_deg.unwrap_or(5.0) * d;
    n.alignment = match c.alignment.mode {
        CfgAlign::AllStates => AlignmentMode::AllStates,
        CfgAlign::NineFirst => AlignmentMode::NineFirst,
    };
    n.heading = match c.alignment.initial_heading_deg {
        Some(h) => HeadingInit::Given { heading_rad: h * d, sigma_rad: sigma },
        None => HeadingInit::GnssVelocity { min_speed_mps: min_speed, sigma_rad: sigma },
    };
    n.track_min_speed_mps = min_speed;
    let i = &c.initial;
    n.initial = InitialState {
        velocity_ned_mps: i.velocity_ned_mps.map(|v| (Vector3::from(v), i.velocity_sigma_mps.unwrap_or(0.5))),
        attitude: match (i.attitude_deg, i.attitude_sigma_deg) {
            (Some(a), Some(s)) => Some((Euler::new(a[0] * d, a[1] * d, a[2] * d), Vector3::from(s) * d)),
            _ => None,
        },
        gyro_bias_radps: i.gyro_bias_deg_per_h.map_or(Vector3::zeros(), |b| Vector3::from(b) * d / 3600.0),
        accel_bias_mps2: i.accel_bias_mg.map_or(Vector3::zeros(), |b| Vector3::from(b) * config::MPS2_PER_MG),
    };
    n.dd.phase_sign = PhaseSign::OppositeToRange;
    n.dd.sat_state_epoch = SatStateEpoch::TransmitTimeReceiveFrame;
    if let Some(s) = c.gnss.carrier_phase_sigma_m {
        n.dd.sigma_floor_zenith_m = s;
    }
    n.validate().map_err(|e| bad(format!("the navigator refuses this configuration: {e}")))?;
    Ok(n)
}

/// The `[estimate]` blocks into the navigator's settings, SI (the keys are checked when the configuration is
/// read): random constants with the configured priors and starting values.
fn apply_estimate(e: &config::EstimateConfig, n: &mut NavConfig) {
    let d = std::f64::consts::PI / 180.0;
    let cal = &mut n.calibration;
    if let Some(t) = e.time_offset {
        cal.time_offset_s = t.initial_s;
        cal.time_offset = Some(ErrorModel::random_constant(t.sigma_s));
    }
    if let Some(a) = e.mounting {
        cal.mounting_rpy_rad = a.initial_deg.map_or(Vector3::zeros(), |v| Vector3::from(v) * d);
        cal.mounting = Some(ErrorModel::random_constant(a.sigma_deg * d));
    }
    if let Some(t) = e.wheel_latency {
        cal.wheel_latency_s = t.initial_s;
        cal.wheel_latency = Some(ErrorModel::random_constant(t.sigma_s));
    }
    if let Some(l) = e.wheel_lever_arm {
        cal.wheel_lever_arm = Some(ErrorModel::random_constant(l.sigma_m));
    }
    if let Some(l) = e.antenna_lever_arm {
        n.lever_arm_state = Some(ErrorModel::random_constant(l.sigma_m));
    }
    if let Some(k) = e.wheel_scale {
        n.calibration.wheel_scale = k.initial_ppm * 1e-6;
        n.odometer_scale = Some(ErrorModel::random_constant(k.sigma_ppm * 1e-6));
    }
}

/// The priors (1-sigma, dimensionless) of the blocks only some state sets estimate: the gyro error
/// matrix's z column (18 states) and the gyro and accelerometer scale factors (21 states, or the
/// scale-misalignment extra states).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockPriors {
    /// Gyro z column.
    pub gyro_z_column: f64,
    /// Gyro scale factors.
    pub gyro_scale: f64,
    /// Accelerometer scale factors.
    pub accel_scale: f64,
}

/// The block priors of configuration `c` run with `states` instead of its own `filter.states` (as
/// `gins sweep --states` does): required for the blocks `states` estimates, an error naming the missing key
/// otherwise, never a silent default; a block `states` does not estimate gets a valid unused value.
pub fn block_priors(c: &RunConfig, states: StateSet) -> Result<BlockPriors, Error> {
    let bad = |reason: String| Error::Config { file: c.source.clone(), reason };
    let si = c.imu.noise.to_si_with(c.imu.preset, c.imu.noise_from_data).map_err(bad)?;
    block_priors_of(c, &si, states)
}

fn block_priors_of(c: &RunConfig, si: &config::ImuNoiseSi, states: StateSet) -> Result<BlockPriors, Error> {
    let bad = |reason: String| Error::Config { file: c.source.clone(), reason };
    // The priors only some state sets use: required by those, never silently defaulted for them.
    let need = |v: Option<f64>, key: &str, why: &str| {
        v.ok_or_else(|| bad(format!("`imu.noise.{key}` is missing: {why} (or give an `imu.preset`)")))
    };
    let uses_matrix = c.extra(ExtraState::GyroScaleMisalignment) || c.extra(ExtraState::AccelScaleMisalignment);
    // A prior for a block that is never in the layout: any valid value, unused.
    const UNUSED: f64 = 1e-3;
    let gyro_z_column = match states {
        StateSet::Eighteen => need(
            si.initial_gyro_z_column_sigma,
            "initial_gyro_z_column_sigma_ppm",
            "18 states estimate the gyro z column",
        )?,
        _ => si.initial_gyro_z_column_sigma.unwrap_or(UNUSED),
    };
    let (gyro_scale, accel_scale) = if matches!(states, StateSet::TwentyOne) || uses_matrix {
        (
            need(si.initial_gyro_scale_sigma, "initial_gyro_scale_sigma_ppm", "the scale-factor states need it")?,
            need(si.initial_accel_scale_sigma, "initial_accel_scale_sigma_ppm", "the scale-factor states need it")?,
        )
    } else {
        (UNUSED, UNUSED)
    };
    Ok(BlockPriors { gyro_z_column, gyro_scale, accel_scale })
}

/// Kingston raw observations as double-difference input (L1 ADR in the NovAtel sign; satellite clock
/// changes taken as zero, see below).
pub fn carrier_epochs(raw: &[io::kingston::ObsEpoch]) -> Vec<Arc<ObsEpoch>> {
    raw.iter()
        .map(|e| {
            Arc::new(ObsEpoch {
                time: e.time,
                sats: e
                    .sats
                    .iter()
                    .map(|s| SatObs {
                        sv: s.sv,
                        phase_cycles: s.adr_l1_cycles,
                        phase_sigma_cycles: s.sigma_adr_l1_cycles.max(1e-3),
                        wavelength_m: L1_WAVELENGTH_M,
                        cn0_dbhz: s.cn0_l1_dbhz,
                        lock_time_s: s.lock_time_l1_s,
                        sat_pos_e_m: s.sat_pos_e_m,
                        sat_vel_e_mps: s.sat_vel_e_mps,
                        // The `dt_sv` column is printed to 1 us (300 m) and `sat_clk_corr_m` is missing in 63 %
                        // of rows, so the satellite clock change over a differencing interval is taken as zero:
                        // GPS clock drifts are below 1e-11 s/s, 3 mm over 1 s (p95 where the correction is
                        // known). A quantised dt_sv would put 300 m steps into the time differences.
                        sat_clock_s: 0.0,
                    })
                    .collect(),
            })
        })
        .collect()
}

/// Which optional inputs to read (the 8 MB of raw observations are only needed for double differences).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// Read the raw carrier-phase observations.
    pub carrier: bool,
    /// Read the wheel speeds.
    pub wheel: bool,
}

impl LoadOptions {
    /// What the configuration's measurement switches use.
    pub fn for_config(c: &RunConfig) -> Self {
        Self { carrier: c.measurements.double_differences, wheel: c.measurements.wheel_speed }
    }

    /// Everything configured (for the outage sweep's variants).
    pub fn all() -> Self {
        Self { carrier: true, wheel: true }
    }
}

/// Read the inputs of a configuration.
pub fn load(c: &RunConfig, what: LoadOptions) -> Result<LoadedRun, Error> {
    let (mut imu, capture) = c.read_imu_with_stats()?;
    let (samples, injection) = inject_imu(c, std::mem::take(&mut imu.samples))?;
    imu.samples = samples;
    let (fixes, reference) = c.read_gnss_and_reference()?;
    let velocities = c.read_gnss_velocity()?.unwrap_or_default();
    // A KF-GINS GNSS file carries velocities only in its 13-column form: asked for, they must be there.
    if c.measurements.velocity
        && velocities.is_empty()
        && c.inputs.gnss.format == config::GnssFormat::KfGins
        && !fixes.iter().any(|f| f.vel_ned_mps.is_some())
    {
        return Err(Error::Config {
            file: c.source.clone(),
            reason: format!(
                "`measurements.velocity = true` but {} has no velocity (7-column KF-GINS lines only; the 13-column \
                 form carries it)",
                c.inputs.gnss.path.display()
            ),
        });
    }
    let reference = reference.unwrap_or_default();
    // The wheel time offset is applied once, by the reader call.
    let wheel = if what.wheel { c.read_wheel_speed()?.unwrap_or_default() } else { Vec::new() };
    let carrier =
        if what.carrier { c.read_raw_obs()?.map(|r| carrier_epochs(&r)).unwrap_or_default() } else { Vec::new() };
    // IMU, GNSS and reference must share time (a wrong GPS week, or files of different days, would otherwise
    // navigate nothing and say nothing).
    let span = |a: Option<GpsTime>, b: Option<GpsTime>| a.zip(b).map(|(a, b)| io::TimeSpan::new(a, b));
    let mut spans = Vec::new();
    if let Some(s) = span(imu.samples.first().map(|s| s.t_start()), imu.samples.last().map(|s| s.t_end)) {
        spans.push((format!("IMU ({})", c.inputs.imu.path.display()), s?));
    }
    if let Some(s) = span(fixes.first().map(|f| f.time), fixes.last().map(|f| f.time)) {
        spans.push((format!("GNSS ({})", c.inputs.gnss.path.display()), s?));
    }
    if let (Some(f), Some(s)) =
        (&c.inputs.reference, span(reference.first().map(|r| r.time), reference.last().map(|r| r.time)))
    {
        spans.push((format!("reference ({})", f.path.display()), s?));
    }
    let named: Vec<(&str, io::TimeSpan)> = spans.iter().map(|(n, s)| (n.as_str(), *s)).collect();
    io::check_overlap(&named)?;
    let reference_point = match c.inputs.reference.as_ref().map(|r| r.format) {
        Some(config::ReferenceFormat::RtklibPos) => ReferencePointKind::Antenna,
        _ => ReferencePointKind::Imu,
    };
    let m = &c.measurements;
    let policy = Policy {
        positions: m.position,
        velocities: true,
        carrier: m.double_differences.then_some(None),
        wheel: m.wheel_speed,
        nhc: m.nhc,
    };
    let imu_gaps = imu.gaps.iter().map(|g| (g.start, g.length_s)).collect();
    let measured = if c.imu.noise_from_data {
        let criteria = ins_core::allan::StaticCriteria::default();
        Some(noise::estimate(&imu.samples, &fixes, &criteria).map_err(|e| Error::Config {
            file: c.source.clone(),
            reason: format!("`imu.noise_from_data = true` on {}: {e}", c.inputs.imu.path.display()),
        })?)
    } else {
        None
    };
    let velocity_latency = if c.gnss.velocity_latency_from_positions {
        Some(crate::calibration::velocity_latency_from_positions(&fixes).map_err(|e| Error::Config {
            file: c.source.clone(),
            reason: format!("`gnss.velocity_latency_from_positions = true` on {}: {e}", c.inputs.gnss.path.display()),
        })?)
    } else {
        None
    };
    let mut nav = nav_config_with(c, measured.as_ref())?;
    if let Some(m) = velocity_latency {
        nav.velocity_latency_s = m.latency_s;
    }
    let turn_time_offset = if c.estimate.time_offset.is_some_and(|t| t.initial_from_turns) {
        let m = crate::calibration::imu_time_offset_from_turns(&imu.samples, &fixes).map_err(|e| Error::Config {
            file: c.source.clone(),
            reason: format!("`estimate.time_offset.initial_from_turns = true`: {e}"),
        })?;
        nav.calibration.time_offset_s = m.offset_s;
        Some(m)
    } else {
        None
    };
    Ok(LoadedRun {
        config: c.clone(),
        recording: Recording {
            name: c.name.clone().unwrap_or_else(|| "run".into()),
            imu: imu.samples,
            fixes,
            velocities,
            velocity_sigma_mps: c.gnss.velocity_sigma_mps.unwrap_or(0.1),
            carrier,
            wheel,
            reference,
            reference_point,
        },
        nav,
        policy,
        imu_gaps,
        injection,
        capture,
        velocity_latency,
        turn_time_offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    const TEXT: &str = r#"
[inputs]
gps_week = 1485
imu = { path = "imu.txt", format = "kf-gins" }
gnss = { path = "gnss.txt", format = "kf-gins" }
[imu]
sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
preset = "siimu01"
[imu.inject]
preset = "siimu01"
seed = 4
[gnss]
antenna_lever_arm_m = [0.0, 0.0, 0.0]
[filter]
states = 15
[measurements]
position = true
[alignment]
mode = "nine-first"
[output]
solution = "out.csv"
"#;

    fn config(text: &str) -> Result<RunConfig, Error> {
        let dir = std::env::temp_dir().join(format!("gins-eval-inject-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["imu.txt", "gnss.txt"] {
            std::fs::write(dir.join(f), "").unwrap();
        }
        RunConfig::from_toml_str(text, &dir.join("run.toml"), None)
    }

    fn samples() -> Vec<ImuSample> {
        let t0 = GpsTime::from_week_sow(1485, 0.0).unwrap();
        (1..=200)
            .map(|k| {
                ImuSample::new(t0.add_nanos(k * 10_000_000), 0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -0.098))
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn inject_key_is_read_and_applied() {
        let c = config(TEXT).unwrap();
        let inj = c.imu.inject.unwrap();
        assert_eq!((inj.preset, inj.seed), (config::ImuPreset::Siimu01, 4));
        let clean = samples();
        let (out, rep) = inject_imu(&c, clean.clone()).unwrap();
        let want = ins_sim::inject::inject(&clean, &ins_sim::ImuSpec::siimu01(), 4).unwrap();
        assert_eq!(out, want.samples);
        assert_eq!(rep, Some(want.report));
        assert_ne!(out, clean);
        // Without the table the samples pass through untouched.
        let c = config(&TEXT.replace("[imu.inject]\npreset = \"siimu01\"\nseed = 4\n", "")).unwrap();
        assert!(c.imu.inject.is_none());
        assert_eq!(inject_imu(&c, clean.clone()).unwrap(), (clean, None));
    }

    #[test]
    fn kf_gins_velocity_comes_from_the_13_column_form_only() {
        let dir = std::env::temp_dir().join(format!("gins-eval-kfvel-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let imu: String = (1..=300).map(|k| format!("{}.{:02} 0 0 0 0 0 -0.098\n", 100 + k / 100, k % 100)).collect();
        std::fs::write(dir.join("imu.txt"), imu).unwrap();
        let seven = "100.00 30.5 114.3 20.0 0.5 0.5 1.0\n101.00 30.5 114.3 20.0 0.5 0.5 1.0\n";
        let thirteen = "100.00 30.5 114.3 20.0 1 2 0 0.5 0.5 1.0 0.1 0.1 0.1\n101.00 30.5 114.3 20.0 1 2 0 0.5 0.5 1.0 0.1 0.1 0.1\n";
        let text = TEXT
            .replace("[imu.inject]\npreset = \"siimu01\"\nseed = 4\n", "")
            .replace("[measurements]\nposition = true", "[measurements]\nposition = true\nvelocity = true");
        let path = dir.join("run.toml");
        std::fs::write(&path, &text).unwrap();
        std::fs::write(dir.join("gnss.txt"), seven).unwrap();
        let c = RunConfig::from_toml_str(&text, &path, None).unwrap();
        let e = load(&c, LoadOptions { carrier: false, wheel: false }).unwrap_err().to_string();
        assert!(e.contains("gnss.txt") && e.contains("no velocity"), "{e}");
        std::fs::write(dir.join("gnss.txt"), thirteen).unwrap();
        let run = load(&c, LoadOptions { carrier: false, wheel: false }).unwrap();
        assert!(run.nav.use_gnss_velocity);
        assert_eq!(run.recording.fixes[0].vel_ned_mps, Some(Vector3::new(1.0, 2.0, 0.0)));
    }

    #[test]
    fn inject_key_errors_name_the_key() {
        let e = config(&TEXT.replace("seed = 4", "sead = 4")).unwrap_err().to_string();
        assert!(e.contains("sead"), "{e}");
        let e =
            config(&TEXT.replace("preset = \"siimu01\"\nseed", "preset = \"siimu02\"\nseed")).unwrap_err().to_string();
        assert!(e.contains("siimu02"), "{e}");
        let e = config(&TEXT.replace("seed = 4", "seed = -1")).unwrap_err().to_string();
        assert!(e.contains("seed") || e.contains("-1"), "{e}");
    }

    /// A configuration over KF-GINS files written here: a stationary 100 Hz IMU over `imu_sow` (first and
    /// last tag, s of week 1485) and 1 Hz fixes over `gnss_sow`; `edit` changes the base text (without
    /// the injection).
    fn kfgins_run(
        test: &str,
        imu_sow: (f64, f64),
        gnss_sow: (f64, f64),
        edit: impl Fn(String) -> String,
    ) -> Result<RunConfig, Error> {
        use std::fmt::Write as _;
        let dir = std::env::temp_dir().join(format!("gins-eval-load-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut imu = String::new();
        let n = ((imu_sow.1 - imu_sow.0) * 100.0).round() as usize;
        for k in 0..=n {
            // At rest, body FRD: the accelerometers sense -g along down.
            writeln!(imu, "{:.3} 0 0 0 0 0 -0.0980665", imu_sow.0 + k as f64 * 0.01).unwrap();
        }
        let mut gnss = String::new();
        for s in 0..=(gnss_sow.1 - gnss_sow.0).round() as usize {
            writeln!(gnss, "{:.3} 44.23 -76.49 90.0 0.02 0.02 0.03", gnss_sow.0 + s as f64).unwrap();
        }
        std::fs::write(dir.join("imu.txt"), imu).unwrap();
        std::fs::write(dir.join("gnss.txt"), gnss).unwrap();
        let text = edit(TEXT.replace("[imu.inject]\npreset = \"siimu01\"\nseed = 4\n", ""));
        RunConfig::from_toml_str(&text, &dir.join("run.toml"), None)
    }

    #[test]
    fn inputs_that_do_not_overlap_in_time_are_refused_naming_both() {
        let c = kfgins_run("apart", (1000.0, 1010.0), (5000.0, 5010.0), |t| t).unwrap();
        match load(&c, LoadOptions::for_config(&c)) {
            Err(Error::NoOverlap { first, second, first_span, second_span }) => {
                // The IMU ends first; each names its file.
                assert!(first.starts_with("IMU") && first.contains("imu.txt"), "{first}");
                assert!(second.starts_with("GNSS") && second.contains("gnss.txt"), "{second}");
                let week = |sow: f64| GpsTime::from_week_sow(1485, sow).unwrap();
                assert_eq!((first_span.end(), second_span.start()), (week(1010.0), week(5000.0)));
            }
            other => panic!("expected a no-overlap error, got {other:?}"),
        }
        // Touching is not overlapping either: the GNSS starts where the IMU ends.
        let c = kfgins_run("touch", (1000.0, 1010.0), (1010.0, 1020.0), |t| t).unwrap();
        assert!(matches!(load(&c, LoadOptions::for_config(&c)), Err(Error::NoOverlap { .. })));
    }

    #[test]
    fn overlapping_inputs_load_into_the_navigator_types() {
        let c = kfgins_run("overlap", (1000.0, 1010.0), (1005.0, 1020.0), |t| t).unwrap();
        let run = load(&c, LoadOptions::for_config(&c)).unwrap();
        // 1001 tags: the first sample gets the interval after it, so the samples tile [999.99, 1010].
        assert_eq!(run.recording.imu.len(), 1001);
        assert_eq!(run.recording.fixes.len(), 16);
        let week = |sow: f64| GpsTime::from_week_sow(1485, sow).unwrap();
        assert_eq!(run.recording.imu[0].t_end, week(1000.0));
        assert_eq!(run.recording.fixes[0].time, week(1005.0));
        // The policy follows the measurement switches: positions, no carrier, no wheel.
        assert!(run.policy.positions && run.policy.carrier.is_none() && !run.policy.wheel);
        assert!(run.imu_gaps.is_empty() && run.injection.is_none() && run.capture.is_none());
    }

    #[test]
    fn the_navigator_settings_come_from_the_keys() {
        let robust = |t: String| t + "[filter.robust]\nreject_from_sigma = 5.0\nfault_window_s = 12.0\n";
        let c = kfgins_run("keys", (1000.0, 1010.0), (1000.0, 1010.0), robust).unwrap();
        let n = nav_config(&c).unwrap();
        assert_eq!((n.robust.reject_from, n.robust.fault_window_s), (5.0, 12.0));
        assert_eq!(n.robust.downweight_from, gins_nav::RobustConfig::default().downweight_from);
        assert_eq!(n.state_set, KfStateSet::Bias15);
        // The SiIMU01 preset's noise in the filter's terms: ARW 0.3 deg/sqrt(h), bias instability 5 deg/h
        // over 100 s as a random walk of PSD 2 sigma^2 / tau from the 100 deg/h turn-on sigma.
        let d = std::f64::consts::PI / 180.0;
        approx::assert_relative_eq!(n.imu.gyro_arw_rad_per_sqrt_s.x, 0.3 * d / 60.0, max_relative = 1e-12);
        approx::assert_relative_eq!(n.imu.gyro_bias.sigma.x, 100.0 * d / 3600.0, max_relative = 1e-12);
        let psd = 2.0 * (5.0 * d / 3600.0f64).powi(2) / 100.0;
        approx::assert_relative_eq!(n.imu.gyro_bias.psd.x, psd, max_relative = 1e-12);
        // 18 states without a preset need the z-column prior, and the error names it.
        let eighteen = |t: String| {
            t.replace("preset = \"siimu01\"\n", "").replace("states = 15", "states = 18")
                + "[imu.noise]\ngyro_arw_deg_per_sqrt_h = 0.3\naccel_vrw_mps_per_sqrt_h = 0.1\n\
                   gyro_bias_instability_deg_per_h = 1.0\ngyro_bias_tau_s = 3600.0\naccel_bias_instability_mg = 0.1\n\
                   accel_bias_tau_s = 3600.0\ninitial_gyro_bias_sigma_deg_per_h = 10.0\n\
                   initial_accel_bias_sigma_mg = 1.0\n"
        };
        let c = kfgins_run("eighteen", (1000.0, 1010.0), (1000.0, 1010.0), eighteen).unwrap();
        assert_eq!(c.imu.preset, None);
        let e = nav_config(&c).unwrap_err().to_string();
        assert!(e.contains("imu.noise.initial_gyro_z_column_sigma_ppm"), "{e}");
    }
}
