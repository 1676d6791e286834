//! Helpers shared by the integration tests of ssrl-nostd.
#![allow(dead_code)]

use ssrl_nostd::{Learner, StepObserver, StepRecord, Synapses};

/// Every bit of a learner's observable state, for "unchanged" assertions.
pub fn fingerprint<const I: usize, const O: usize, const W: usize>(
    learner: &Learner<I, O, W>,
) -> Vec<u32> {
    let matrices = [
        *learner.mu(),
        *learner.sigma(),
        learner.trace_mu(),
        learner.trace_sigma(),
    ];
    let mut bits: Vec<u32> = matrices
        .iter()
        .flat_map(|m| m.iter().map(|v| v.to_bits()))
        .collect();
    bits.extend(learner.window().oldest_first().map(|v| v.to_bits()));
    bits.push(learner.trials());
    bits
}

/// Records every step's inputs, drawn weights (NaN where an inactive input's weight
/// was not drawn, so a test that used one would fail) and activations.
#[derive(Default)]
pub struct Recorder<const I: usize, const O: usize> {
    pub steps: Vec<([f32; I], Synapses<I, O>, [f32; O])>,
}

impl<const I: usize, const O: usize> StepObserver<I, O> for Recorder<I, O> {
    fn observe(&mut self, record: &StepRecord<'_, I, O>) {
        let weights = Synapses::from_fn(|i, j| record.weight(i, j).unwrap_or(f32::NAN));
        for (i, &x) in record.inputs.iter().enumerate() {
            for j in 0..O {
                assert_eq!(record.weight(i, j).is_some(), x != 0.0, "drawn iff active");
            }
        }
        self.steps
            .push((*record.inputs, weights, *record.activations));
    }
}

/// Synapses from their values in column-major order (all inputs of output 0 first).
pub fn column_major<const I: usize, const O: usize>(values: &[f32]) -> Synapses<I, O> {
    assert_eq!(values.len(), I * O, "column_major: wrong number of values");
    Synapses::from_fn(|i, j| values[j * I + i])
}
