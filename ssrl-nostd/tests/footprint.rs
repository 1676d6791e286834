//! The learner's RAM is a deterministic figure, so it is asserted: the paper's
//! 19 × 2 × 800 learner must fit the original e-puck's budget of 4 KiB.

use ssrl_nostd::DefaultRng;
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl};

#[test]
fn the_paper_learner_fits_in_4_kib() {
    let bytes = size_of::<PaperLearner>();
    println!("PaperLearner: {bytes} bytes");
    // 4 matrices × 38 × 4 B = 608 B, the window 800 × 4 B = 3200 B, config and counters.
    assert!(bytes >= 608 + 3200, "{bytes}: smaller than its own arrays?");
    assert!(bytes <= 4096, "{bytes} bytes > 4 KiB");
    assert!(size_of::<PaperRandomControl>() <= 512);
    // xoshiro128++'s 16 bytes of state and nothing else: a lifetime resumes from its
    // seed (a stream per trial), not from a position.
    assert_eq!(size_of::<DefaultRng>(), 16);
}
