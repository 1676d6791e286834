//! Prints the RAM footprint of the crate's types: `cargo run -p ssrl-nostd --example footprint`.

use ssrl_nostd::vision::CameraLine;
use ssrl_nostd::{Config, DefaultRng, PaperLearner, PaperRandomControl, RewardWindow, Synapses};

fn main() {
    let rows = [
        (
            "PaperLearner (19 × 2, window 800)",
            size_of::<PaperLearner>(),
        ),
        (
            "  of which the reward window",
            size_of::<RewardWindow<800>>(),
        ),
        (
            "  of which one synapse matrix (μ, σ, Ê_μ or Ê_σ)",
            size_of::<Synapses<19, 2>>(),
        ),
        ("  of which Config", size_of::<Config>()),
        ("PaperRandomControl", size_of::<PaperRandomControl>()),
        ("DefaultRng (Xoshiro128++)", size_of::<DefaultRng>()),
        ("CameraLine (60 classified pixels)", size_of::<CameraLine>()),
    ];
    for (name, bytes) in rows {
        println!("{name:<52} {bytes:>5} bytes");
    }
}
