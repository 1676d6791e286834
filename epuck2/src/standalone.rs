//! The standalone obstacle-avoidance mode's own rules (firmware-epuck2, selector
//! position 4): what the robot does between two trials with no operator, when it
//! saves its learned state, and when it gives up. All of them are this firmware's
//! choices — the task (`ssrl_nostd::obstacle`) is silent on them.
//!
//! - **A trial begins where the robot is.** After a trial that ended on contact, the
//!   robot first backs off and turns away ([`recovery`]): [`BACK_OFF_TICKS`] control
//!   periods straight back at [`RECOVERY_SPEED_CM_S`] (1 s, 5 cm), then
//!   [`TURN_TICKS`] turning on the spot away from the side whose readings were the
//!   larger at the contact ([`turn_away`]; about 56°). Nothing is sensed meanwhile: a wall behind is not seen. After a trial that
//!   ran to its last step the next one starts at once.
//! - **Saves** every [`SAVE_EVERY`] trials learned since the last save (ssrl-store's
//!   default period, `endurance::DEFAULT_SAVE_PERIOD`: at most 10 trials lost to a
//!   power cut), between trials, with the wheels stopped ([`save_due`]).
//! - **Giving up**: a trial that fails (a refused reading, a refused command) leaves the
//!   learner as it was; after [`MAX_CONSECUTIVE_FAILURES`] failed trials in a row the
//!   mode stops the wheels and waits for a reset ([`Failures`]).
//!
//! ```
//! use epuck2::standalone::{recovery, turn_away, Turn};
//! use ssrl_nostd::obstacle::Proximity;
//! // Touching on the front right (IR0): back off, then turn left, away from it.
//! let hit = Proximity { readings: [0.95, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1], contact: true };
//! assert_eq!(turn_away(&hit), Turn::Left);
//! let [back, turn] = recovery(Turn::Left);
//! assert!(back.left_cm_s < 0.0 && back.right_cm_s < 0.0);
//! assert!(turn.left_cm_s < 0.0 && turn.right_cm_s > 0.0); // left wheel back: turns left
//! ```

use ssrl_nostd::obstacle::Proximity;

/// The wheels' surface speed while recovering, cm/s (the wheel check's 5 cm/s).
pub const RECOVERY_SPEED_CM_S: f32 = 5.0;

/// Control periods backing off after a contact: 1 s at 30 Hz.
pub const BACK_OFF_TICKS: u32 = 30;

/// Control periods turning on the spot after backing off: 0.5 s at 30 Hz, 2.5 cm of
/// each wheel's travel: 2 × 2.5 / 5.1 rad ≈ 56° with the wheels 5.1 cm apart (Enki's
/// e-puck, `ssrl-arena`'s `WHEEL_DISTANCE`).
pub const TURN_TICKS: u32 = 15;

/// Trials learned between two saves.
pub const SAVE_EVERY: u32 = 10;

/// Failed trials in a row after which the mode stops.
pub const MAX_CONSECUTIVE_FAILURES: u32 = 10;

/// Which way to turn on the spot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Turn {
    /// Counter-clockwise seen from above: left wheel back, right wheel forward.
    Left,
    /// Clockwise.
    Right,
}

/// Away from the side that sees more: the sum of the right side's readings (IR0,
/// IR1, IR2) against the left's (IR7, IR6, IR5); left on a tie (a head-on contact).
/// The rear sensors (IR3, IR4) do not count. A reading that is not a number counts
/// as 0.
pub fn turn_away(at_contact: &Proximity) -> Turn {
    let r = &at_contact.readings;
    let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
    let right = finite(r[0]) + finite(r[1]) + finite(r[2]);
    let left = finite(r[7]) + finite(r[6]) + finite(r[5]);
    if left > right {
        Turn::Right
    } else {
        Turn::Left
    }
}

/// One part of the recovery: both wheels' speeds (cm/s) held for `ticks` control
/// periods.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Manoeuvre {
    /// Left wheel, cm/s (negative: backwards).
    pub left_cm_s: f32,
    /// Right wheel, cm/s.
    pub right_cm_s: f32,
    /// Control periods.
    pub ticks: u32,
}

/// Back off straight, then turn on the spot toward `turn`.
pub const fn recovery(turn: Turn) -> [Manoeuvre; 2] {
    let v = RECOVERY_SPEED_CM_S;
    let (left, right) = match turn {
        Turn::Left => (-v, v),
        Turn::Right => (v, -v),
    };
    [
        Manoeuvre {
            left_cm_s: -v,
            right_cm_s: -v,
            ticks: BACK_OFF_TICKS,
        },
        Manoeuvre {
            left_cm_s: left,
            right_cm_s: right,
            ticks: TURN_TICKS,
        },
    ]
}

/// Whether to save after a trial: `trials` learned so far, `saved_at` the count at the
/// last save (or at boot). True once [`SAVE_EVERY`] trials have been learned since
/// then (a failed trial learns nothing, so it brings no save).
pub const fn save_due(trials: u32, saved_at: u32) -> bool {
    trials.saturating_sub(saved_at) >= SAVE_EVERY
}

/// Failed trials in a row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Failures {
    in_a_row: u32,
}

impl Failures {
    /// None yet.
    pub const fn new() -> Failures {
        Failures { in_a_row: 0 }
    }

    /// A trial that completed: the count starts again.
    pub fn succeeded(&mut self) {
        self.in_a_row = 0;
    }

    /// A trial that failed; true when the mode must stop
    /// ([`MAX_CONSECUTIVE_FAILURES`] in a row).
    pub fn failed(&mut self) -> bool {
        self.in_a_row = self.in_a_row.saturating_add(1);
        self.in_a_row >= MAX_CONSECUTIVE_FAILURES
    }

    /// Failed trials in a row so far.
    pub const fn in_a_row(&self) -> u32 {
        self.in_a_row
    }
}
