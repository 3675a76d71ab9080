//! What the navigator did with its input: one row of counters per measurement kind.

use std::collections::BTreeMap;
use std::fmt;

/// The kinds of measurement the navigator applies, in the order it applies those of one epoch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeasurementKind {
    /// GNSS position fix.
    Position,
    /// Change between two consecutive rejected fixes (a constant fix fault cancels in it).
    FixDisplacement,
    /// GNSS velocity.
    Velocity,
    /// Time-differenced carrier-phase double differences.
    DoubleDifference,
    /// Wheel (odometer) speed.
    Wheel,
    /// A user-defined model ([`crate::Observation::Model`]), by its label.
    User(&'static str),
    /// Non-holonomic constraint.
    Nhc,
    /// Zero-velocity update.
    Zupt,
}

impl MeasurementKind {
    /// Short name for tables and files.
    pub fn as_str(&self) -> &'static str {
        match self {
            MeasurementKind::Position => "position",
            MeasurementKind::FixDisplacement => "fix displacement",
            MeasurementKind::Velocity => "velocity",
            MeasurementKind::DoubleDifference => "double differences",
            MeasurementKind::Wheel => "wheel speed",
            MeasurementKind::User(l) => l,
            MeasurementKind::Nhc => "NHC",
            MeasurementKind::Zupt => "ZUPT",
        }
    }
}

/// The fate of the measurements of one kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KindCounters {
    /// Measurements offered.
    pub offered: u64,
    /// Applied with full weight.
    pub applied: u64,
    /// Applied with less than full weight (robust weighting).
    pub downweighted: u64,
    /// Rejected (too far from the prediction).
    pub rejected: u64,
    /// Applied without the gate (re-anchoring after a persistent fault, or while initialising).
    pub ungated: u64,
    /// Refused: the model could not be formed (bad values, too few satellites), or the measurement was not
    /// at the INS epoch.
    pub refused: u64,
    /// Not used because of the navigator's state (not initialised, heading unknown).
    pub not_used: u64,
}

impl KindCounters {
    /// Applied in any way (full, reduced weight or ungated).
    pub fn used(&self) -> u64 {
        self.applied + self.downweighted + self.ungated
    }
}

/// Counters of what the navigator did with its input.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NavCounters {
    /// IMU samples mechanized.
    pub imu_samples: u64,
    /// IMU gaps bridged by holding the rates.
    pub imu_gaps_bridged: u64,
    /// IMU gaps too long to bridge: the navigator re-initialised from the next fix.
    pub imu_gaps_reinitialised: u64,
    /// Heading re-seeded from the GNSS track while aligning.
    pub heading_reseeds: u64,
    /// Position re-anchored to the fixes after a persistent consistent offset.
    pub reanchors: u64,
    /// Covariance scaled up because the filter was overconfident (fading memory).
    pub fadings: u64,
    /// Per measurement kind.
    pub kinds: BTreeMap<MeasurementKind, KindCounters>,
}

impl NavCounters {
    /// The counters of one kind (zeros if none was offered).
    pub fn kind(&self, k: MeasurementKind) -> KindCounters {
        self.kinds.get(&k).copied().unwrap_or_default()
    }

    pub(crate) fn bump(&mut self, k: MeasurementKind) -> &mut KindCounters {
        self.kinds.entry(k).or_default()
    }
}

impl fmt::Display for NavCounters {
    /// A table: one row per measurement kind, then the IMU and alignment events.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<20} {:>8} {:>8} {:>12} {:>8} {:>8} {:>8} {:>8}",
            "measurement", "offered", "applied", "downweighted", "rejected", "ungated", "refused", "not used"
        )?;
        for (k, c) in &self.kinds {
            writeln!(
                f,
                "{:<20} {:>8} {:>8} {:>12} {:>8} {:>8} {:>8} {:>8}",
                k.as_str(),
                c.offered,
                c.applied,
                c.downweighted,
                c.rejected,
                c.ungated,
                c.refused,
                c.not_used
            )?;
        }
        write!(
            f,
            "IMU samples {}, gaps bridged {}, gaps re-initialised {}, heading re-seeds {}, re-anchors {}, fadings {}",
            self.imu_samples,
            self.imu_gaps_bridged,
            self.imu_gaps_reinitialised,
            self.heading_reseeds,
            self.reanchors,
            self.fadings
        )
    }
}
