//! The stochastic-synapse network of paper Fig. 1: binary inputs fully connected to
//! tanh outputs, every weight drawn afresh from N(μ, σ) on every step.

use nalgebra::SMatrix;
use rand_core::Rng;

use crate::gaussian;

/// One value per synapse: row `i` is the input, column `j` the output.
pub type Synapses<const I: usize, const O: usize> = SMatrix<f32, I, O>;

/// What one step of a network did, handed to a [`StepObserver`].
#[derive(Clone, Copy, Debug)]
pub struct StepRecord<'a, const I: usize, const O: usize> {
    /// Steps taken earlier in this trial (0 on the first step).
    pub step: u32,
    /// The inputs x(t).
    pub inputs: &'a [bool; I],
    /// The weights w(t) sampled for this step (Eq. 1).
    pub weights: &'a Synapses<I, O>,
    /// The activations a(t) (Eq. 2).
    pub activations: &'a [f32; O],
}

/// Sees every step's sampled weights, for logging, plots or verification.
///
/// The unit type `()` is the observer that does nothing; being generic, it
/// compiles to nothing.
pub trait StepObserver<const I: usize, const O: usize> {
    /// Called once per step, after the weights are sampled and the activations computed.
    fn observe(&mut self, record: &StepRecord<'_, I, O>);
}

impl<const I: usize, const O: usize> StepObserver<I, O> for () {
    #[inline(always)]
    fn observe(&mut self, _record: &StepRecord<'_, I, O>) {}
}

/// One forward pass (Eq. 1, 2): samples every weight w_ij ~ N(μ_ij, σ_ij) and computes
/// a_j = tanh(Σ_i x_i w_ij), the sum running over the active inputs in index order.
///
/// The random stream is fixed by this order: the raw bits of all weights are drawn
/// first, output by output (column-major: all inputs of output 0, then of output 1,
/// …), then whatever redraws the sampler's rare slow path needs, weight by weight.
///
/// `per_synapse(j, i, w)` is called once per synapse right after its weight is drawn,
/// so a learner can fold its trace update into this single pass over the synapses.
#[inline(always)]
pub fn forward<const I: usize, const O: usize, R: Rng + ?Sized>(
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
    inputs: &[bool; I],
    rng: &mut R,
    mut per_synapse: impl FnMut(usize, usize, f32),
) -> (Synapses<I, O>, [f32; O]) {
    // All raw bits first, in one tight loop (the generator's state stays in registers).
    let mut bits = [[0u32; I]; O];
    for b in bits.as_flattened_mut() {
        *b = rng.next_u32();
    }
    let mut weights = Synapses::<I, O>::zeros();
    let mut outputs = [0.0; O];
    let columns = weights
        .data
        .0
        .iter_mut()
        .zip(&mu.data.0)
        .zip(&sigma.data.0)
        .zip(&bits);
    for (j, ((((w_col, mu_col), sigma_col), bits_col), a)) in
        columns.zip(outputs.iter_mut()).enumerate()
    {
        let mut sum = 0.0;
        let synapses = w_col
            .iter_mut()
            .zip(mu_col)
            .zip(sigma_col)
            .zip(inputs)
            .zip(bits_col);
        for (i, ((((w, &m), &s), &x), &b)) in synapses.enumerate() {
            *w = m + s * gaussian::standard_normal_from_bits(b, rng);
            if x {
                sum += *w;
            }
            per_synapse(j, i, *w);
        }
        *a = libm::tanhf(sum);
    }
    (weights, outputs)
}
