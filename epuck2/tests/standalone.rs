//! The standalone obstacle mode's rules: the recovery after a contact, the save
//! schedule and the failure count, each at and just past its case.

use epuck2::standalone::{
    BACK_OFF_TICKS, Failures, MAX_CONSECUTIVE_FAILURES, RECOVERY_SPEED_CM_S, SAVE_EVERY,
    TURN_TICKS, Turn, recovery, save_due, turn_away,
};
use ssrl_nostd::obstacle::Proximity;

fn seen(readings: [f32; 8]) -> Proximity {
    Proximity {
        readings,
        contact: true,
    }
}

#[test]
fn the_robot_turns_away_from_the_side_that_sees_more() {
    // Right side (IR0-IR2) ahead by a hair: turn left.
    assert_eq!(
        turn_away(&seen([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.499])),
        Turn::Left
    );
    // Left side (IR5-IR7) ahead by a hair: turn right.
    assert_eq!(
        turn_away(&seen([0.499, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5])),
        Turn::Right
    );
    assert_eq!(
        turn_away(&seen([0.0, 0.0, 0.3, 0.0, 0.0, 0.31, 0.0, 0.0])),
        Turn::Right
    );
    // A tie (head-on) turns left.
    assert_eq!(
        turn_away(&seen([0.9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.9])),
        Turn::Left
    );
    // The rear sensors do not count.
    assert_eq!(
        turn_away(&seen([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1])),
        Turn::Right
    );
    assert_eq!(
        turn_away(&seen([0.1, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])),
        Turn::Left
    );
    // Not a number counts as 0 (the driver never gives one; this never panics).
    assert_eq!(
        turn_away(&seen([f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1])),
        Turn::Right
    );
    assert_eq!(
        turn_away(&seen([0.1, 0.0, 0.0, 0.0, 0.0, f32::INFINITY, 0.0, 0.0])),
        Turn::Left
    );
}

#[test]
fn the_recovery_backs_off_straight_then_turns_on_the_spot() {
    let v = RECOVERY_SPEED_CM_S;
    for (turn, left, right) in [(Turn::Left, -v, v), (Turn::Right, v, -v)] {
        let [back, spin] = recovery(turn);
        assert_eq!((back.left_cm_s, back.right_cm_s), (-v, -v));
        assert_eq!(back.ticks, BACK_OFF_TICKS);
        assert_eq!((spin.left_cm_s, spin.right_cm_s), (left, right));
        assert_eq!(spin.ticks, TURN_TICKS);
    }
    // 1 s back (5 cm at 5 cm/s), 0.5 s turning, at the 30 Hz control rate.
    assert_eq!((BACK_OFF_TICKS, TURN_TICKS), (30, 15));
    let turned_deg = 2.0 * v * TURN_TICKS as f32 / 30.0 / 5.1 * 180.0 / core::f32::consts::PI;
    assert!((turned_deg - 56.2).abs() < 0.1, "{turned_deg}");
}

#[test]
fn a_save_is_due_every_ten_trials_learned_and_not_one_before() {
    assert_eq!(SAVE_EVERY, 10);
    assert!(!save_due(0, 0));
    assert!(!save_due(9, 0));
    assert!(save_due(10, 0));
    assert!(save_due(11, 0));
    // Counted from the boot's snapshot, not from 0.
    assert!(!save_due(1_239, 1_230));
    assert!(save_due(1_240, 1_230));
    // A count below the last save (never happens) is no save, not a wrap.
    assert!(!save_due(5, 6));
    assert!(save_due(u32::MAX, u32::MAX - 10));
}

#[test]
fn the_mode_gives_up_at_the_tenth_failure_in_a_row_only() {
    let mut f = Failures::new();
    for k in 1..MAX_CONSECUTIVE_FAILURES {
        assert!(!f.failed(), "failure {k}");
    }
    assert_eq!(f.in_a_row(), MAX_CONSECUTIVE_FAILURES - 1);
    f.succeeded();
    assert_eq!(f.in_a_row(), 0);
    for _ in 1..MAX_CONSECUTIVE_FAILURES {
        assert!(!f.failed());
    }
    assert!(f.failed());
    assert!(f.failed(), "and stays given up");
    assert_eq!(MAX_CONSECUTIVE_FAILURES, 10);
}
