//! The names of a run's choices: the control law ([`ControllerChoice`])
//! and the kind of the driver's manoeuvre ([`ExcitationKind`]), each with
//! its accepted names and [`FromStr`]; an unknown name is an
//! [`UnknownName`] listing the accepted ones.

use core::fmt;
use core::str::FromStr;

use sbw_core::control::Kind;

use super::Field;

/// A name that is not one of the accepted ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was named (`"controller"`, `"excitation"`).
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// The accepted names.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown {} '{}' (expected ", self.what, self.got)?;
        for (i, n) in self.expected.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "'{n}'")?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for UnknownName {}

/// The control law of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerChoice {
    /// Open loop (9).
    Open,
    /// Torque control (13).
    Torque,
    /// Position control (25), (29).
    Position,
    /// Motor off (identification test a).
    Off,
    /// `M_mot = c_ref θ_mot + k_ref ω_mot` (identification test b).
    Reference,
    /// The excitation is the motor torque, hands off (identification test c).
    Motor,
}

impl ControllerChoice {
    /// All six, in the order of [`NAMES`](Self::NAMES).
    pub const ALL: [ControllerChoice; 6] = [
        ControllerChoice::Open,
        ControllerChoice::Torque,
        ControllerChoice::Position,
        ControllerChoice::Off,
        ControllerChoice::Reference,
        ControllerChoice::Motor,
    ];

    /// The three haptic controllers.
    pub const HAPTIC: [ControllerChoice; 3] = [
        ControllerChoice::Open,
        ControllerChoice::Torque,
        ControllerChoice::Position,
    ];

    /// Accepted names (`"open_loop"`, the [`Kind`] name, is also accepted
    /// for `"open"`).
    pub const NAMES: &'static [&'static str] =
        &["open", "torque", "position", "none", "reference", "motor"];

    /// The name (`"open"`, …, `"none"`, …).
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// A one-line description, with the paper's equation numbers.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            ControllerChoice::Open => "Open loop (9)",
            ControllerChoice::Torque => "Torque control (13)",
            ControllerChoice::Position => "Position control (25), (29)",
            ControllerChoice::Off => "Motor off (identification test a)",
            ControllerChoice::Reference => {
                "M_mot = c_ref θ_mot + k_ref ω_mot (identification test b)"
            }
            ControllerChoice::Motor => {
                "The excitation is the motor torque, hands off (identification test c)"
            }
        }
    }

    /// The haptic kind, for the three haptic controllers.
    #[must_use]
    pub fn kind(self) -> Option<Kind> {
        match self {
            ControllerChoice::Open => Some(Kind::OpenLoop),
            ControllerChoice::Torque => Some(Kind::Torque),
            ControllerChoice::Position => Some(Kind::Position),
            _ => None,
        }
    }
}

impl FromStr for ControllerChoice {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        if s == "open_loop" {
            return Ok(ControllerChoice::Open);
        }
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownName {
                what: "controller",
                got: s.to_owned(),
                expected: Self::NAMES,
            })
    }
}

/// The kind of the driver's manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExcitationKind {
    /// Step at `t0`.
    Step,
    /// Sine at `hz`.
    Sine,
    /// Logarithmic chirp `f0 → f1` over `duration`.
    Chirp,
    /// Multisine in `[f0, f1]`, seeded phases.
    Multisine,
    /// Band-limited noise up to `cutoff_hz`.
    Noise,
}

impl ExcitationKind {
    /// All five, in the order of [`NAMES`](Self::NAMES).
    pub const ALL: [ExcitationKind; 5] = [
        ExcitationKind::Step,
        ExcitationKind::Sine,
        ExcitationKind::Chirp,
        ExcitationKind::Multisine,
        ExcitationKind::Noise,
    ];

    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["step", "sine", "chirp", "multisine", "noise"];

    /// The name.
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The fields of this kind, as the fields of [`Excitation`](sbw_core::excitation::Excitation) (and the keys
    /// of a Python excitation dict).
    #[must_use]
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            ExcitationKind::Step => &["amplitude", "t0"],
            ExcitationKind::Sine => &["amplitude", "hz"],
            ExcitationKind::Chirp => &["amplitude", "f0", "f1", "duration"],
            ExcitationKind::Multisine => &["rms", "f0", "f1", "tones"],
            ExcitationKind::Noise => &["rms", "cutoff_hz"],
        }
    }

    /// The field that holds the size of the excitation: `amplitude`, or
    /// `rms` for multisine and noise.
    #[must_use]
    pub fn size_field(self) -> Field {
        match self {
            ExcitationKind::Multisine | ExcitationKind::Noise => Field::Rms,
            _ => Field::Amplitude,
        }
    }
}

impl FromStr for ExcitationKind {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownName {
                what: "excitation",
                got: s.to_owned(),
                expected: Self::NAMES,
            })
    }
}
