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

/// Samples every weight, w_ij ~ N(μ_ij, σ_ij) (Eq. 1), output by output (column-major:
/// all inputs of output 0, then of output 1, …) — the order that fixes the random stream.
#[inline]
pub fn sample_weights<const I: usize, const O: usize, R: Rng + ?Sized>(
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
    rng: &mut R,
) -> Synapses<I, O> {
    let mut weights = Synapses::<I, O>::zeros();
    for ((w_col, mu_col), sigma_col) in weights.data.0.iter_mut().zip(&mu.data.0).zip(&sigma.data.0)
    {
        for ((w, &m), &s) in w_col.iter_mut().zip(mu_col).zip(sigma_col) {
            *w = gaussian::normal(rng, m, s);
        }
    }
    weights
}

/// a_j = tanh(Σ_i x_i w_ij) (Eq. 2); the sum runs over the active inputs in index order.
#[inline]
pub fn activations<const I: usize, const O: usize>(
    inputs: &[bool; I],
    weights: &Synapses<I, O>,
) -> [f32; O] {
    let mut out = [0.0; O];
    for (a, w_col) in out.iter_mut().zip(&weights.data.0) {
        let sum: f32 = w_col
            .iter()
            .zip(inputs)
            .filter(|&(_, &x)| x)
            .map(|(&w, _)| w)
            .sum();
        *a = libm::tanhf(sum);
    }
    out
}
