//! The moments a fault is injected at: what the driver does, whether a
//! controller switch is under way, and the state the bench checks it
//! reached before the injection.

use sbw_core::control::Kind;
use sbw_core::excitation::Excitation;

/// When, in the closed loop, the fault comes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Moment {
    /// Hands on, the driver holding the wheel still (a step of the
    /// intended angle to 0.1 rad at the start, settled long before the
    /// injection): constant torque, no motion.
    Steady,
    /// Mid-manoeuvre: the driver steering a 0.3 rad, 1 Hz sine, the fault
    /// injected [`MANOEUVRE_PHASE`] periods after a zero crossing of the
    /// intended angle: the motor turning at about 75 % of its peak rate
    /// with about 55 % of the peak torque (the table lists both).
    Manoeuvre,
    /// During a controller switch: the driver steering with band-limited
    /// noise (0.15 rad RMS, 2 Hz), `Haptic::switch_to(Torque)` from
    /// position control in the injection period, on that period's
    /// measurement. A fault detected in that very period comes first: the
    /// switch is then not made (a latched fault refuses it).
    Switch,
    /// The same switch [`SWITCH_LEAD`] periods before the injection: the
    /// fault comes during the incoming controller's fade-in.
    FadeIn,
}

/// Where in the sine's half period (500 periods) [`Moment::Manoeuvre`]
/// injects: 45° past the zero crossing.
pub const MANOEUVRE_PHASE: u64 = 125;

/// Periods between the switch and the injection in [`Moment::FadeIn`]
/// (the fade-in's time constant is 50 ms).
pub const SWITCH_LEAD: u64 = 5;

impl Moment {
    /// All of them, in table order.
    pub const ALL: [Moment; 4] = [
        Moment::Steady,
        Moment::Manoeuvre,
        Moment::Switch,
        Moment::FadeIn,
    ];

    /// The column title.
    pub const fn title(self) -> &'static str {
        match self {
            Moment::Steady => "hands-on steady",
            Moment::Manoeuvre => "mid-manoeuvre",
            Moment::Switch => "at a controller switch",
            Moment::FadeIn => "5 ms into the switch's fade-in",
        }
    }

    /// The driver, in words.
    pub const fn driver(self) -> &'static str {
        match self {
            Moment::Steady => {
                "holds the wheel still at 0.1 rad (intended angle stepped at the start)"
            }
            Moment::Manoeuvre => {
                "steers a 0.3 rad, 1 Hz sine; injected 125 ms past a zero crossing"
            }
            Moment::Switch | Moment::FadeIn => "steers band-limited noise (0.15 rad RMS, 2 Hz)",
        }
    }

    /// The controller at the injection, in words.
    pub const fn controller(self) -> &'static str {
        match self {
            Moment::Steady | Moment::Manoeuvre => "position",
            Moment::Switch => {
                "position → torque in the injection period (refused when the fault is detected in that period)"
            }
            Moment::FadeIn => "position → torque 5 periods before (fade-in τ = 50 ms)",
        }
    }

    /// How much more torque than the fault-free run (peak, and largest
    /// change per period) a held or late sample may cause \[Nm\]: the kick
    /// of a motor angle held one period while the motor turns at about
    /// 1 rad/s, with room: measured 0.7 Nm under position control (margin
    /// 1 Nm), 1.6 Nm under torque control (margin 2.5 Nm), whose
    /// high-frequency gain `(1 + K_p,M) J_ref ω_f²` is ≈ 3900 Nm/rad for
    /// the preset (ahead of the filter `F`).
    pub const fn peak_margin(self) -> f64 {
        match self {
            Moment::Steady | Moment::Manoeuvre => 1.0,
            Moment::Switch | Moment::FadeIn => 2.5,
        }
    }

    /// What the driver does.
    pub fn excitation(self) -> Excitation {
        match self {
            Moment::Steady => Excitation::Step {
                amplitude: 0.1,
                t0: 0.0,
            },
            Moment::Manoeuvre => Excitation::Sine {
                amplitude: 0.3,
                hz: 1.0,
            },
            Moment::Switch | Moment::FadeIn => Excitation::Noise {
                rms: 0.15,
                cutoff_hz: 2.0,
            },
        }
    }

    /// The switch, as periods before the injection and the kind switched
    /// to (from position control).
    pub fn switch(self) -> Option<(u64, Kind)> {
        match self {
            Moment::Switch => Some((0, Kind::Torque)),
            Moment::FadeIn => Some((SWITCH_LEAD, Kind::Torque)),
            Moment::Steady | Moment::Manoeuvre => None,
        }
    }
}
