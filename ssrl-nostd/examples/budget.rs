//! A budget check: how much RAM a learner sized for your robot takes, held to your
//! budget at compile time.
//!
//! `cargo run -p ssrl-nostd --example budget`
//!
//! Every size is a const generic, so a learner's footprint is known when the firmware
//! compiles: a `const` assertion turns a budget into a build error, before anything
//! is flashed. (Flash, stack and time per step are measured on the target: see
//! `firmware-example/BUDGETS.md` and its test.)

use core::mem::size_of;

use ssrl_nostd::paper::vision::CameraLine;
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl};
use ssrl_nostd::{Config, DefaultRng, Learner, RewardWindow, Synapses};

/// The project's RAM budget for the paper's learner (README, Budgets): 4 KiB.
const PAPER_BUDGET: usize = 4096;
// Fails the build, not a run, when the learner outgrows its budget.
const _: () = assert!(size_of::<PaperLearner>() <= PAPER_BUDGET);

/// Your robot: say 8 proximity bits + 12 camera bits + bias, 3 motors, a window of
/// 20 % of a 1000-trial lifetime, in the original e-puck's 8 KiB of RAM with half of
/// it for everything else.
type MyLearner = Learner<21, 3, 200>;
const MY_BUDGET: usize = 4096;
const _: () = assert!(size_of::<MyLearner>() <= MY_BUDGET);

fn main() {
    let rows = [
        (
            "PaperLearner (19 × 2, window 800)",
            size_of::<PaperLearner>(),
            Some(PAPER_BUDGET),
        ),
        (
            "  of which the reward window",
            size_of::<RewardWindow<800>>(),
            None,
        ),
        (
            "  of which one synapse matrix (μ, σ, Ê_μ or Ê_σ)",
            size_of::<Synapses<19, 2>>(),
            None,
        ),
        ("  of which Config", size_of::<Config>(), None),
        ("PaperRandomControl", size_of::<PaperRandomControl>(), None),
        ("DefaultRng (Xoshiro128++)", size_of::<DefaultRng>(), None),
        (
            "CameraLine (60 classified pixels)",
            size_of::<CameraLine>(),
            None,
        ),
        (
            "MyLearner (21 × 3, window 200)",
            size_of::<MyLearner>(),
            Some(MY_BUDGET),
        ),
    ];
    for (name, bytes, budget) in rows {
        match budget {
            Some(b) => println!(
                "{name:<52} {bytes:>5} bytes (budget {b}: {} % used)",
                bytes * 100 / b
            ),
            None => println!("{name:<52} {bytes:>5} bytes"),
        }
    }
}
