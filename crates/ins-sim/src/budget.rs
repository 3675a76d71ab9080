//! The paper's INS error budget (INS ERROR ANALYSIS, Tables 3 to 6) in closed form, with a report that sets
//! it beside the printed figures.
//!
//! Each source of Tables 3 (gyro) and 4 (accelerometer) is a closed-form horizontal position error after `t`
//! seconds of free inertial navigation ([`position_error_m`], the formula exactly as printed). Beside it,
//! [`physical_error_m`] is what the same manoeuvre does to a strapdown mechanization, derived here and
//! checked by simulation (`budget_sim`): it differs from the printed formula in two rows.
//!
//! - Gyro bias instability `D`: a constant residual bias tilts the platform at `D t`; gravity leaks in as
//!   `g D t`; twice integrated: `g D t^3 / 6`.
//! - Gyro scale factor `Sf` over a heading change `dH`: heading error `Sf dH`; a later acceleration `Acc`
//!   along track is resolved `Sf dH` off: cross-track `sin(Sf dH) Acc t^2 / 2`.
//! - Angle random walk `N` (rad/sqrt(s)): tilt `N W(t)`, position `g N int (t - s)^2 / 2 dW`, variance
//!   `g^2 N^2 t^5 / 20`: `g N t^(5/2) / sqrt(20)` (the paper's `ARW / (60 * 57.29)` converts deg/rt-h).
//! - Gyro misalignment `mis` (x or y gyro sensing rotation about z) over `dH`: printed `mis dH g t^2 / 2`.
//!   The misaligned gyro's axis turns with the body, so the tilt it leaves is the *chord*, not the arc:
//!   `mis |int_0^dH e^(i psi) d psi| = 2 mis sin(dH / 2)`, i.e. `2 mis` after a U-turn, not `pi mis`
//!   (factor `2 / pi = 0.64`; a full circle leaves no tilt at all).
//! - Accelerometer bias instability `B`: `B t^2 / 2`.
//! - Accelerometer scale factor: an acceleration `Acc` for `T` seconds leaves a velocity error `Sf Acc T`,
//!   which grows to `Acc Sf T t` over an outage `t` that follows it.
//! - Velocity random walk `V` (m/s/sqrt(s)): position `int (t - s) dW`, variance `V^2 t^3 / 3`, so
//!   `V t^(3/2) / sqrt(3)`. The paper prints `sqrt(6)`, which is `sqrt(2)` too small.
//!
//! The printed figures of Tables 5 and 6 follow these printed formulas except in two rows, as
//! [`budget_report`] shows: the gyro noise row (0.07 / 1.13 m printed; 0.3 deg/rt-h gives 0.060 / 0.943 m, the
//! printed figures need about 0.36 deg/rt-h) and the accelerometer scale-factor row (0.49 / 4.42 m printed are
//! `Sf Acc t^2 / 2` with `Acc = 0.5 g`; the printed formula with 0.5 m/s^2 for 10 s gives 0.10 / 0.30 m).

use std::fmt;

use crate::imu::{DEG_PER_H, DEG_PER_RTH, G0_MPS2, MILLI_G, MPS_PER_RTH};

/// One error source of Tables 3 and 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// Gyro bias instability (Table 3 row 1).
    GyroBiasInstability,
    /// Gyro scale factor over a turn (Table 3 row 2).
    GyroScaleFactor,
    /// Gyro angle random walk (Table 3 row 3).
    GyroNoise,
    /// Gyro axis misalignment over a turn (Table 3 row 4).
    GyroMisalignment,
    /// Accelerometer bias instability (Table 4 row 1).
    AccelBiasInstability,
    /// Accelerometer scale factor (Table 4 row 2).
    AccelScaleFactor,
    /// Accelerometer velocity random walk (Table 4 row 3).
    AccelNoise,
    /// Accelerometer axis misalignment (Table 4 row 4: no figure in the paper).
    AccelMisalignment,
}

impl Source {
    /// All sources, in the tables' order.
    pub const ALL: [Source; 8] = [
        Source::GyroBiasInstability,
        Source::GyroScaleFactor,
        Source::GyroNoise,
        Source::GyroMisalignment,
        Source::AccelBiasInstability,
        Source::AccelScaleFactor,
        Source::AccelNoise,
        Source::AccelMisalignment,
    ];

    /// The row's name as the paper prints it.
    pub fn name(self) -> &'static str {
        match self {
            Source::GyroBiasInstability => "gyro bias instability",
            Source::GyroScaleFactor => "gyro scale factor",
            Source::GyroNoise => "gyro noise (ARW)",
            Source::GyroMisalignment => "gyro axis misalign",
            Source::AccelBiasInstability => "accel bias instability",
            Source::AccelScaleFactor => "accel scale factor",
            Source::AccelNoise => "accel noise (VRW)",
            Source::AccelMisalignment => "accel axis misalign",
        }
    }

    /// The formula as printed in Table 3 / 4.
    pub fn printed_formula(self) -> &'static str {
        match self {
            Source::GyroBiasInstability => "g D t^3 / 6",
            Source::GyroScaleFactor => "sin(Sf dH) t^2 Acc / 2",
            Source::GyroNoise => "g ARW t^(5/2) / sqrt(20)",
            Source::GyroMisalignment => "mis dH g t^2 / 2",
            Source::AccelBiasInstability => "Bias t^2 / 2",
            Source::AccelScaleFactor => "Acc Sf T t",
            Source::AccelNoise => "VRW t^(3/2) / sqrt(6)",
            Source::AccelMisalignment => "-",
        }
    }
}

/// A sensor specification and the manoeuvres of the budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BudgetSpec {
    /// Name for the report.
    pub name: &'static str,
    /// Residual gyro bias (the bias instability), rad/s.
    pub gyro_bias_instability_radps: f64,
    /// Gyro scale factor error (dimensionless).
    pub gyro_scale_factor: f64,
    /// Angle random walk, rad/sqrt(s).
    pub gyro_arw_rad_per_rts: f64,
    /// Gyro axis misalignment, rad.
    pub gyro_misalignment_rad: f64,
    /// Residual accelerometer bias (the bias instability), m/s^2.
    pub accel_bias_instability_mps2: f64,
    /// Accelerometer scale factor error.
    pub accel_scale_factor: f64,
    /// Velocity random walk, m/s/sqrt(s).
    pub accel_vrw_mps_per_rts: f64,
    /// Accelerometer axis misalignment, rad (no row formula in the paper).
    pub accel_misalignment_rad: f64,
    /// Heading change of the turn manoeuvre (`dH`), rad.
    pub heading_change_rad: f64,
    /// Acceleration after / during the heading change for the gyro scale-factor row (`Acc`), m/s^2.
    pub turn_accel_mps2: f64,
    /// Acceleration of the accelerometer scale-factor manoeuvre (`Acc`), m/s^2.
    pub accel_mps2: f64,
    /// How long that acceleration lasts (`T`), s.
    pub accel_duration_s: f64,
    /// Gravity, m/s^2.
    pub g_mps2: f64,
}

impl BudgetSpec {
    /// The inputs of the paper's Tables 5 and 6 (SiIMU01): 5 deg/h, 1500 ppm, 0.3 deg/rt-h, 1 mrad; 0.5 mg,
    /// 2000 ppm, 1 m/s/rt-h; a 180-degree turn, 2 m/s^2; 0.5 m/s^2 for 10 s.
    pub fn siimu01_paper() -> Self {
        Self {
            name: "SiIMU01 (paper Tables 5 and 6)",
            gyro_bias_instability_radps: 5.0 * DEG_PER_H,
            gyro_scale_factor: 1500e-6,
            gyro_arw_rad_per_rts: 0.3 * DEG_PER_RTH,
            gyro_misalignment_rad: 1e-3,
            accel_bias_instability_mps2: 0.5 * MILLI_G,
            accel_scale_factor: 2000e-6,
            accel_vrw_mps_per_rts: 1.0 * MPS_PER_RTH,
            accel_misalignment_rad: 1e-3,
            heading_change_rad: std::f64::consts::PI,
            turn_accel_mps2: 2.0,
            accel_mps2: 0.5,
            accel_duration_s: 10.0,
            g_mps2: G0_MPS2,
        }
    }

    /// The budget inputs of an IMU error specification, with the paper's manoeuvres. The rows are
    /// horizontal position errors, driven by the tilt (x, y) gyros and the horizontal (x, y)
    /// accelerometers of a level vehicle, so the per-axis noise and instability enter as the larger of
    /// the x and y values.
    pub fn from_imu(imu: &crate::imu::ImuSpec) -> Self {
        let horizontal = |v: &nalgebra::Vector3<f64>| v.x.max(v.y);
        Self {
            name: imu.name,
            gyro_bias_instability_radps: horizontal(&imu.gyro.bias_instability_radps),
            gyro_scale_factor: imu.gyro.scale_factor,
            gyro_arw_rad_per_rts: horizontal(&imu.gyro.arw_rad_per_rts),
            gyro_misalignment_rad: imu.gyro.misalignment_rad,
            accel_bias_instability_mps2: horizontal(&imu.accel.bias_instability_mps2),
            accel_scale_factor: imu.accel.scale_factor,
            accel_vrw_mps_per_rts: horizontal(&imu.accel.vrw_mps_per_rts),
            accel_misalignment_rad: imu.accel.misalignment_rad,
            ..Self::siimu01_paper()
        }
    }

    /// Whether every input and manoeuvre equals `other`'s (the name aside).
    pub fn same_inputs(&self, other: &BudgetSpec) -> bool {
        BudgetSpec { name: other.name, ..*self } == *other
    }

    /// The input of a row, in the paper's units.
    pub fn input_label(&self, s: Source) -> String {
        match s {
            Source::GyroBiasInstability => format!("D = {:.3} deg/h", self.gyro_bias_instability_radps / DEG_PER_H),
            Source::GyroScaleFactor => format!("Sf = {:.0} ppm", self.gyro_scale_factor * 1e6),
            Source::GyroNoise => format!("ARW = {:.3} deg/rt-h", self.gyro_arw_rad_per_rts / DEG_PER_RTH),
            Source::GyroMisalignment => format!("mis = {:.2} mrad", self.gyro_misalignment_rad * 1e3),
            Source::AccelBiasInstability => format!("Bias = {:.3} mg", self.accel_bias_instability_mps2 / MILLI_G),
            Source::AccelScaleFactor => format!("Sf = {:.0} ppm", self.accel_scale_factor * 1e6),
            Source::AccelNoise => format!("VRW = {:.3} m/s/rt-h", self.accel_vrw_mps_per_rts / MPS_PER_RTH),
            Source::AccelMisalignment => format!("mis = {:.2} mrad", self.accel_misalignment_rad * 1e3),
        }
    }
}

/// The position error after `t_s` seconds from the formula of Table 3 / 4 exactly as printed, m; `None` for
/// the accelerometer misalignment row, which has no formula.
pub fn position_error_m(spec: &BudgetSpec, source: Source, t_s: f64) -> Option<f64> {
    let g = spec.g_mps2;
    let t = t_s;
    Some(match source {
        Source::GyroBiasInstability => g * spec.gyro_bias_instability_radps * t.powi(3) / 6.0,
        Source::GyroScaleFactor => {
            (spec.gyro_scale_factor * spec.heading_change_rad).sin() * t * t * spec.turn_accel_mps2 / 2.0
        }
        Source::GyroNoise => g * spec.gyro_arw_rad_per_rts * t.powf(2.5) / 20f64.sqrt(),
        Source::GyroMisalignment => spec.gyro_misalignment_rad * spec.heading_change_rad * g * t * t / 2.0,
        Source::AccelBiasInstability => spec.accel_bias_instability_mps2 * t * t / 2.0,
        Source::AccelScaleFactor => spec.accel_mps2 * spec.accel_scale_factor * spec.accel_duration_s * t,
        Source::AccelNoise => spec.accel_vrw_mps_per_rts * t.powf(1.5) / 6f64.sqrt(),
        Source::AccelMisalignment => return None,
    })
}

/// The position error a strapdown mechanization actually shows for the row's manoeuvre, m (see the module
/// doc; 1-sigma per horizontal axis for the noise rows). Differs from [`position_error_m`] in the
/// misalignment row (chord, not arc) and the VRW row (`sqrt(3)`, not `sqrt(6)`).
pub fn physical_error_m(spec: &BudgetSpec, source: Source, t_s: f64) -> Option<f64> {
    let g = spec.g_mps2;
    let t = t_s;
    match source {
        Source::GyroMisalignment => {
            Some(2.0 * (spec.heading_change_rad / 2.0).sin().abs() * spec.gyro_misalignment_rad * g * t * t / 2.0)
        }
        Source::AccelNoise => Some(spec.accel_vrw_mps_per_rts * t.powf(1.5) / 3f64.sqrt()),
        _ => position_error_m(spec, source, t_s),
    }
}

/// The figure printed in Table 5 / 6 for `t_s` = 10 or 30 s, m (`None` where the paper prints none).
pub fn paper_figure_m(source: Source, t_s: f64) -> Option<f64> {
    let col = if (t_s - 10.0).abs() < 1e-9 {
        0
    } else if (t_s - 30.0).abs() < 1e-9 {
        1
    } else {
        return None;
    };
    let v: [Option<f64>; 2] = match source {
        Source::GyroBiasInstability => [Some(0.04), Some(1.07)],
        Source::GyroScaleFactor => [Some(0.47), None],
        Source::GyroNoise => [Some(0.07), Some(1.13)],
        Source::GyroMisalignment => [Some(1.54), Some(13.87)],
        Source::AccelBiasInstability => [Some(0.25), Some(2.21)],
        Source::AccelScaleFactor => [Some(0.49), Some(4.42)],
        Source::AccelNoise => [Some(0.21), Some(1.11)],
        Source::AccelMisalignment => [None, None],
    };
    v[col]
}

/// How far a printed figure may sit from the formula before the report marks it: 5 %, or half a unit of the
/// last printed digit (0.005 m) where that is larger, so that a figure printed as 0.04 for 0.0396 is not
/// marked for its rounding.
pub fn differs(formula_m: f64, printed_m: f64) -> bool {
    let d = (formula_m - printed_m).abs();
    d > 0.05 * printed_m.abs() && d > 0.005
}

/// One row of the budget table.
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetRow {
    /// Which source.
    pub source: Source,
    /// Formula value at each time, m.
    pub formula_m: Vec<Option<f64>>,
    /// The paper's printed figure at each time, m.
    pub paper_m: Vec<Option<f64>>,
    /// The mechanization's closed form at each time, m.
    pub physical_m: Vec<Option<f64>>,
    /// A simulated value at each time, m, if a simulation was run.
    pub simulated_m: Vec<Option<f64>>,
}

impl BudgetRow {
    /// Whether the printed figure at time index `i` differs from the formula by more than 5 %.
    pub fn marked(&self, i: usize) -> bool {
        matches!((self.formula_m[i], self.paper_m[i]), (Some(f), Some(p)) if differs(f, p))
    }
}

/// Tables 5 and 6 for a spec at a set of times, beside the printed figures.
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetTable {
    /// The specification.
    pub spec: BudgetSpec,
    /// The times, s.
    pub times_s: Vec<f64>,
    /// One row per source.
    pub rows: Vec<BudgetRow>,
    paper: bool,
}

impl BudgetTable {
    /// Evaluate every row at every time. The paper's printed figures are shown only when `spec` has the
    /// paper's inputs and manoeuvres (they are the SiIMU01's).
    pub fn new(spec: &BudgetSpec, times_s: &[f64]) -> Self {
        let paper = spec.same_inputs(&BudgetSpec::siimu01_paper());
        let rows = Source::ALL
            .iter()
            .map(|&s| BudgetRow {
                source: s,
                formula_m: times_s.iter().map(|&t| position_error_m(spec, s, t)).collect(),
                paper_m: times_s.iter().map(|&t| if paper { paper_figure_m(s, t) } else { None }).collect(),
                physical_m: times_s.iter().map(|&t| physical_error_m(spec, s, t)).collect(),
                simulated_m: vec![None; times_s.len()],
            })
            .collect();
        Self { spec: *spec, times_s: times_s.to_vec(), rows, paper }
    }

    /// Whether the paper's figures are shown (the spec is the paper's).
    pub fn compares_with_paper(&self) -> bool {
        self.paper
    }

    /// The row of a source.
    pub fn row(&self, s: Source) -> &BudgetRow {
        // Every table holds every source (built from Source::ALL).
        self.rows.iter().find(|r| r.source == s).unwrap_or(&self.rows[0])
    }

    /// The row of a source, mutable (to add simulated values).
    pub fn row_mut(&mut self, s: Source) -> Option<&mut BudgetRow> {
        self.rows.iter_mut().find(|r| r.source == s)
    }

    /// Root-sum-square of the formula values per time (the budget total), m.
    pub fn rss_m(&self) -> Vec<f64> {
        (0..self.times_s.len())
            .map(|i| self.rows.iter().filter_map(|r| r.formula_m[i]).map(|v| v * v).sum::<f64>().sqrt())
            .collect()
    }

    /// The explanations of the marked and physically different rows.
    pub fn notes(&self) -> Vec<String> {
        let sp = &self.spec;
        let mut notes = Vec::new();
        let at = |s: Source, i: usize| self.row(s).formula_m[i].unwrap_or(f64::NAN);
        let paper_spec = self.paper;
        let marked_any = |s: Source| (0..self.times_s.len()).any(|i| self.row(s).marked(i));
        if marked_any(Source::GyroNoise) {
            // ARW that would reproduce the printed 30 s (or 10 s) figure.
            let (t, p) = self
                .times_s
                .iter()
                .rev()
                .find_map(|&t| paper_figure_m(Source::GyroNoise, t).map(|p| (t, p)))
                .unwrap_or((30.0, 1.13));
            let arw = p * 20f64.sqrt() / (sp.g_mps2 * t.powf(2.5)) / DEG_PER_RTH;
            notes.push(format!(
                "gyro noise: the printed figures do not follow from the printed formula with ARW = {:.2} deg/rt-h; \
                 they need ARW = {arw:.2} deg/rt-h (the {t:.0} s figure). Table 3 lists 0.75 deg/rt-h and Table 2 \
                 1 deg/rt-h, which give {:.2} / {:.2} m at {t:.0} s: no printed input reproduces them. The formula \
                 itself is right (g N t^(5/2)/sqrt(20) is the triple integral of white rate noise; simulation agrees).",
                sp.gyro_arw_rad_per_rts / DEG_PER_RTH,
                sp.g_mps2 * 0.75 * DEG_PER_RTH * t.powf(2.5) / 20f64.sqrt(),
                sp.g_mps2 * DEG_PER_RTH * t.powf(2.5) / 20f64.sqrt(),
            ));
        }
        if marked_any(Source::AccelScaleFactor) {
            let alt: Vec<String> = self
                .times_s
                .iter()
                .map(|&t| format!("{:.2}", 0.5 * sp.g_mps2 * sp.accel_scale_factor * t * t / 2.0))
                .collect();
            notes.push(format!(
                "accel scale factor: the printed figures are Sf * Acc * t^2 / 2 with Acc = 0.5 g ({} m), not the \
                 printed Acc * Sf * T * t with Acc = {} m/s^2 for T = {} s. A 0.5 m/s^2 acceleration for 10 s leaves a \
                 velocity error of Sf Acc T = {:.3} m/s, which the formula and the simulation grow linearly.",
                alt.join(" / "),
                sp.accel_mps2,
                sp.accel_duration_s,
                sp.accel_scale_factor * sp.accel_mps2 * sp.accel_duration_s,
            ));
        }
        let any_missing = |s: Source| {
            (0..self.times_s.len()).any(|i| {
                self.row(s).paper_m[i].is_none() && self.row(s).formula_m[i].is_some() && paper_col(self.times_s[i])
            })
        };
        if paper_spec && any_missing(Source::GyroScaleFactor) {
            notes.push(
                "gyro scale factor: the paper prints no 30 s figure. The formula's t^2 assumes Acc lasts the whole \
                 outage; the note's 'acceleration of 2 m/s^2 for 10 s' followed by 20 s at constant speed gives \
                 sin(Sf dH) Acc T (t - T/2) instead."
                    .to_string(),
            );
        }
        let mis_ratio = at(Source::GyroMisalignment, 0).max(1e-300);
        let phys = self.row(Source::GyroMisalignment).physical_m[0].unwrap_or(f64::NAN);
        if (phys / mis_ratio - 1.0).abs() > 0.05 {
            notes.push(format!(
                "gyro misalignment: the mechanization gives {:.2} of the printed formula (the paper's printed \
                 figures do follow the formula): the x/y gyro that senses the z rotation turns with the body, so the tilt it leaves \
                 after a heading change dH is 2 mis sin(dH/2) (the chord), not mis dH (the arc). Small turns agree; \
                 a U-turn gives 2/pi; a full circle none. With both x and y gyros misaligned by mis the tilt is \
                 sqrt(2) larger (0.90 of the formula for a U-turn).",
                phys / mis_ratio
            ));
        }
        let vrw = self.row(Source::AccelNoise);
        if let (Some(f), Some(p)) = (vrw.formula_m[0], vrw.physical_m[0]) {
            if (p / f - 1.0).abs() > 0.05 {
                notes.push(format!(
                    "accel noise: VRW t^(3/2)/sqrt(6) is sqrt(2) too small (the paper's printed figures do follow \
                     it): velocity error V W(t) integrated once has variance V^2 t^3 / 3, so the 1-sigma is \
                     V t^(3/2)/sqrt(3) ({}). Simulation agrees with sqrt(3).",
                    vrw.physical_m
                        .iter()
                        .map(|v| format!("{:.2} m", v.unwrap_or(f64::NAN)))
                        .collect::<Vec<_>>()
                        .join(" / ")
                ));
            }
        }
        if paper_spec {
            notes.push(
                "inputs: Table 3 prints ARW = 0.75 deg/rt-h and an accelerometer bias instability of 2 mg (Table 4); \
                 Tables 5 and 6 compute with 0.3 deg/rt-h ('based on raw data collected') and 0.5 mg, which are used \
                 here. Table 3 also rounds D = 5 deg/h to 2.4e-5 rad/s (exactly 2.42e-5)."
                    .to_string(),
            );
        }
        notes
    }
}

fn paper_col(t_s: f64) -> bool {
    (t_s - 10.0).abs() < 1e-9 || (t_s - 30.0).abs() < 1e-9
}

fn cell(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.3}"))
}

impl fmt::Display for BudgetTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let has_sim = self.rows.iter().any(|r| r.simulated_m.iter().any(Option::is_some));
        writeln!(f, "INS error budget: {} (position error after t seconds of free inertial, m)", self.spec.name)?;
        if !self.paper {
            writeln!(f, "(the paper's figures are for the SiIMU01 inputs only and are not shown)")?;
        }
        writeln!(
            f,
            "columns per t: formula as printed | paper's printed figure (* = differs by > 5 %) | mechanization closed form{}",
            if has_sim { " | simulation" } else { "" }
        )?;
        write!(f, "{:<24} {:<22} {:<26}", "source", "input", "printed formula")?;
        for t in &self.times_s {
            let head = format!("t = {t:.0} s");
            if has_sim {
                write!(f, " | {head:^35}")?;
            } else {
                write!(f, " | {head:^26}")?;
            }
        }
        writeln!(f)?;
        for r in &self.rows {
            write!(
                f,
                "{:<24} {:<22} {:<26}",
                r.source.name(),
                self.spec.input_label(r.source),
                r.source.printed_formula()
            )?;
            for i in 0..self.times_s.len() {
                let mark = if r.marked(i) { "*" } else { " " };
                write!(
                    f,
                    " | {:>7} {:>7}{} {:>7}",
                    cell(r.formula_m[i]),
                    cell(r.paper_m[i]),
                    mark,
                    cell(r.physical_m[i])
                )?;
                if has_sim {
                    write!(f, " {:>8}", cell(r.simulated_m[i]))?;
                }
            }
            writeln!(f)?;
        }
        write!(f, "{:<74}", "root-sum-square of the formula values")?;
        for v in self.rss_m() {
            write!(f, " | {v:>7.3}")?;
            write!(f, "{:>width$}", "", width = if has_sim { 26 } else { 17 })?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "manoeuvres: gyro scale factor and misalignment after a {:.0} deg turn, Acc = {} m/s^2 after it; accel \
             scale factor: {} m/s^2 for {} s before the outage; noise rows are 1-sigma per horizontal axis",
            self.spec.heading_change_rad.to_degrees(),
            self.spec.turn_accel_mps2,
            self.spec.accel_mps2,
            self.spec.accel_duration_s
        )?;
        for (k, n) in self.notes().iter().enumerate() {
            writeln!(f, "({}) {n}", k + 1)?;
        }
        Ok(())
    }
}

/// The report: Tables 5 and 6 for `spec` at `times_s`, beside the printed figures, with the notes.
pub fn budget_report(spec: &BudgetSpec, times_s: &[f64]) -> String {
    BudgetTable::new(spec, times_s).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows whose printed figures follow from the printed formula with the printed inputs reproduce
    /// them to 5 % (or the rounding of the last printed digit); exactly the two rows DESIGN.md names differ.
    #[test]
    fn consistent_rows_reproduce_the_paper() {
        let t = BudgetTable::new(&BudgetSpec::siimu01_paper(), &[10.0, 30.0]);
        let mut marked = Vec::new();
        for r in &t.rows {
            for i in 0..2 {
                if let (Some(f), Some(p)) = (r.formula_m[i], r.paper_m[i]) {
                    if r.marked(i) {
                        marked.push((r.source, i));
                    } else {
                        assert!(
                            (f - p).abs() <= (0.05 * p).max(0.005),
                            "{:?} at {}: {f} vs {p}",
                            r.source,
                            t.times_s[i]
                        );
                    }
                }
            }
        }
        assert_eq!(
            marked,
            vec![
                (Source::GyroNoise, 0),
                (Source::GyroNoise, 1),
                (Source::AccelScaleFactor, 0),
                (Source::AccelScaleFactor, 1)
            ]
        );
    }

    #[test]
    fn the_printed_values_follow_the_explanations() {
        let s = BudgetSpec::siimu01_paper();
        // Gyro noise: 0.060 and 0.943 m with 0.3 deg/rt-h.
        assert!((position_error_m(&s, Source::GyroNoise, 10.0).unwrap() - 0.0605).abs() < 5e-4);
        assert!((position_error_m(&s, Source::GyroNoise, 30.0).unwrap() - 0.943).abs() < 5e-3);
        // Accel scale: Sf * 0.5 g * t^2 / 2 gives the printed 0.49 / 4.41.
        for (t, p) in [(10.0, 0.49), (30.0, 4.42)] {
            let alt = s.accel_scale_factor * 0.5 * s.g_mps2 * t * t / 2.0;
            assert!((alt - p).abs() < 0.011, "{alt}");
        }
        // Misalignment chord vs arc after a U-turn: 2 / pi.
        let r = physical_error_m(&s, Source::GyroMisalignment, 10.0).unwrap()
            / position_error_m(&s, Source::GyroMisalignment, 10.0).unwrap();
        assert!((r - 2.0 / std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn the_report_prints_every_row_and_the_notes() {
        let rep = budget_report(&BudgetSpec::siimu01_paper(), &[10.0, 30.0]);
        for s in Source::ALL {
            assert!(rep.contains(s.name()), "{s:?}");
        }
        assert!(rep.contains("0.070*") && rep.contains("4.420*"));
        assert!(rep.contains("ARW = 0.36"));
        assert!(rep.contains("sqrt(3)"));
    }
}
