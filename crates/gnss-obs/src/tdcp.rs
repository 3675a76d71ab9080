//! Time-differenced carrier-phase double differences (placeholder, filled next).

/// A satellite identifier (PRN for GPS).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SvId(pub u16);

/// Sign convention of a receiver's carrier-phase output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseSign {
    /// The phase grows with the range (RINEX `L` observables).
    SameAsRange,
    /// The phase shrinks as the range grows: NovAtel ADR (accumulated Doppler range) = minus carrier phase.
    OppositeToRange,
}

/// At which epoch, and in which ECEF frame, satellite positions are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SatStateEpoch {
    /// At signal transmit time, in the ECEF frame of transmit time: the Sagnac rotation is applied here.
    TransmitTimeTransmitFrame,
    /// At signal transmit time, already rotated into the ECEF frame of receive time.
    TransmitTimeReceiveFrame,
    /// At receive time (ECEF of receive time): propagated back by the light time with the satellite velocity,
    /// then rotated.
    ReceiveTime,
}

/// Why a satellite was left out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExclusionReason {
    /// Not observed at both epochs.
    NotInBothEpochs,
}

/// A satellite left out and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exclusion {
    /// The satellite.
    pub sv: SvId,
    /// Why.
    pub reason: ExclusionReason,
}
