//! The stochastic-synapse network of paper Fig. 1: inputs fully connected to
//! tanh outputs, every synapse a Gaussian N(μ, σ) whose weight is drawn afresh on every
//! step it is used.
//!
//! ## Which weights are drawn (Eq. 1)
//!
//! Every synapse has its N(μ_ij, σ_ij); a weight is drawn when it is used. A weight
//! w_ij whose input is off (x_i = 0, binary or real) enters neither the output a_j = tanh(Σ_i x_i w_ij)
//! (Eq. 2) nor either eligibility, x_i (w_ij − μ_ij) (Eq. 4) and x_i (|w_ij − μ_ij| − σ_ij)
//! (Eq. 7): both are multiplied by x_i. Drawing it would change nothing anyone can
//! observe except the generator's position, so [`forward`] draws the weights of the
//! active inputs only. The process is the same in distribution: every weight that is
//! used is an independent, exact N(μ_ij, σ_ij) draw, as before. On the paper's task
//! about 3 of the 19 inputs are active, so a step draws ~6 weights instead of 38.
//! A [`StepRecord`] therefore shows the drawn weights of the active synapses and marks
//! the others as not drawn.

use core::ops::{Index, IndexMut};

use rand_core::Rng;

use crate::{Inputs, gaussian, tanh};

/// One `f32` per synapse of an `I`-input, `O`-output network, stored output by output
/// (column `j` holds the `I` synapses into output `j`), indexed `[(input, output)]`.
///
/// Plain arrays, deliberately: the learner's hot loops walk one output's synapses in
/// input order, and fixed arrays give that loop, and its cost on a Cortex-M4F, without
/// temporaries or a linear-algebra layer in between (measured: nalgebra's dense
/// forward pass costs more on the M4F, firmware-example/BUDGETS.md). With the feature
/// `nalgebra`, `Synapses` converts to and from `SMatrix<f32, I, O>` without a copy, for
/// linear algebra on μ and σ outside the hot loop. Iteration is column-major (all
/// inputs of output 0, then of output 1, …), the order the random stream, the
/// snapshots and the digests use.
///
/// ```
/// use ssrl_nostd::Synapses;
///
/// let mut s = Synapses::<3, 2>::from_fn(|input, output| (10 * output + input) as f32);
/// assert_eq!(s[(2, 1)], 12.0);
/// s[(0, 0)] = -1.0;
/// assert_eq!(s.as_slice(), &[-1.0, 1.0, 2.0, 10.0, 11.0, 12.0]);
/// assert_eq!(s.get(3, 0), None); // out of range: no panic
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synapses<const I: usize, const O: usize> {
    columns: [[f32; I]; O],
}

impl<const I: usize, const O: usize> Synapses<I, O> {
    /// Every synapse set to `value`.
    pub const fn splat(value: f32) -> Self {
        Synapses {
            columns: [[value; I]; O],
        }
    }

    /// From the columns: `columns[j][i]` is the synapse from input `i` to output `j`.
    pub const fn from_columns(columns: [[f32; I]; O]) -> Self {
        Synapses { columns }
    }

    /// Each synapse from `f(input, output)`, column by column.
    pub fn from_fn(mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut columns = [[0.0; I]; O];
        for (j, column) in columns.iter_mut().enumerate() {
            for (i, value) in column.iter_mut().enumerate() {
                *value = f(i, j);
            }
        }
        Synapses { columns }
    }

    /// The columns, one per output.
    pub const fn columns(&self) -> &[[f32; I]; O] {
        &self.columns
    }

    /// The columns, mutably.
    pub fn columns_mut(&mut self) -> &mut [[f32; I]; O] {
        &mut self.columns
    }

    /// All `I × O` values, column-major.
    pub fn as_slice(&self) -> &[f32] {
        self.columns.as_flattened()
    }

    /// All `I × O` values, column-major, mutably.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        self.columns.as_flattened_mut()
    }

    /// The synapse from `input` to `output`, `None` outside the network.
    pub fn get(&self, input: usize, output: usize) -> Option<f32> {
        self.columns.get(output)?.get(input).copied()
    }

    /// Every value, column-major.
    pub fn iter(&self) -> core::slice::Iter<'_, f32> {
        self.as_slice().iter()
    }

    /// Every value, column-major, mutably.
    pub fn iter_mut(&mut self) -> core::slice::IterMut<'_, f32> {
        self.as_mut_slice().iter_mut()
    }

    /// Sets every synapse to `value`.
    pub fn fill(&mut self, value: f32) {
        self.as_mut_slice().fill(value);
    }
}

/// The same values as nalgebra's `I × O` matrix (feature `nalgebra`): both store the
/// columns one after the other, so the conversion moves the array and copies nothing.
///
/// ```
/// # #[cfg(feature = "nalgebra")] {
/// use nalgebra::SMatrix;
/// use ssrl_nostd::Synapses;
///
/// let mu = Synapses::<3, 2>::from_fn(|input, output| (10 * output + input) as f32);
/// let m: SMatrix<f32, 3, 2> = mu.into();
/// assert_eq!(m[(2, 1)], 12.0); // (input, output), as `Synapses` indexes
/// let x = nalgebra::Vector3::new(1.0, 0.5, 0.0);
/// assert_eq!(m.tr_mul(&x), nalgebra::Vector2::new(0.5, 15.5)); // Σ_i x_i μ_ij
/// assert_eq!(Synapses::from(m), mu);
/// # }
/// ```
#[cfg(feature = "nalgebra")]
impl<const I: usize, const O: usize> From<Synapses<I, O>> for nalgebra::SMatrix<f32, I, O> {
    fn from(synapses: Synapses<I, O>) -> Self {
        nalgebra::SMatrix::from_array_storage(nalgebra::ArrayStorage(synapses.columns))
    }
}

/// nalgebra's `I × O` matrix as synapses (feature `nalgebra`), without a copy.
#[cfg(feature = "nalgebra")]
impl<const I: usize, const O: usize> From<nalgebra::SMatrix<f32, I, O>> for Synapses<I, O> {
    fn from(matrix: nalgebra::SMatrix<f32, I, O>) -> Self {
        Synapses {
            columns: matrix.data.0,
        }
    }
}

/// `synapses[(input, output)]`; panics outside the network, as array indexing does
/// ([`Synapses::get`] does not).
impl<const I: usize, const O: usize> Index<(usize, usize)> for Synapses<I, O> {
    type Output = f32;
    fn index(&self, (input, output): (usize, usize)) -> &f32 {
        &self.columns[output][input]
    }
}

impl<const I: usize, const O: usize> IndexMut<(usize, usize)> for Synapses<I, O> {
    fn index_mut(&mut self, (input, output): (usize, usize)) -> &mut f32 {
        &mut self.columns[output][input]
    }
}

/// What one step of a network did, handed to a [`StepObserver`].
///
/// Only the synapses of active inputs have a weight this step (see the [module
/// docs](self)): [`weight`](Self::weight) is `None` for the others.
///
/// ```
/// use ssrl_nostd::{StepRecord, Synapses};
///
/// let inputs = [1.0, 0.0];
/// let drawn = Synapses::<2, 1>::from_columns([[0.7, 0.0]]);
/// let record = StepRecord::new(&inputs, &drawn, &[0.6]);
/// assert_eq!(record.weight(0, 0), Some(0.7));
/// assert_eq!(record.weight(1, 0), None); // input 1 is off: not drawn
/// assert_eq!(record.drawn().collect::<Vec<_>>(), [(0, 0, 0.7)]);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct StepRecord<'a, const I: usize, const O: usize> {
    /// The inputs x(t) (binary inputs as 0 and 1).
    pub inputs: &'a [f32; I],
    /// The drawn weights at the active inputs' synapses; anything elsewhere.
    weights: &'a Synapses<I, O>,
    /// The activations a(t) (Eq. 2).
    pub activations: &'a [f32; O],
}

impl<'a, const I: usize, const O: usize> StepRecord<'a, I, O> {
    /// A record of a step with `inputs`, the weights drawn this step at the active
    /// inputs' synapses of `weights` (its other entries are never read), and the
    /// `activations`.
    pub fn new(
        inputs: &'a [f32; I],
        weights: &'a Synapses<I, O>,
        activations: &'a [f32; O],
    ) -> Self {
        StepRecord {
            inputs,
            weights,
            activations,
        }
    }

    /// The weight w_ij(t) ~ N(μ_ij, σ_ij) drawn this step for the synapse from `input`
    /// to `output`; `None` when that input was 0 (not drawn) or out of range.
    pub fn weight(&self, input: usize, output: usize) -> Option<f32> {
        match self.inputs.get(input) {
            Some(&x) if x != 0.0 => self.weights.get(input, output),
            _ => None,
        }
    }

    /// Every drawn weight as `(input, output, w)`, output by output, inputs in order.
    pub fn drawn(&self) -> impl Iterator<Item = (usize, usize, f32)> + '_ {
        (0..O).flat_map(move |j| (0..I).filter_map(move |i| self.weight(i, j).map(|w| (i, j, w))))
    }
}

/// Sees every step's drawn weights, for logging, plots or verification. It is
/// called once per step, so an observer that needs the step index counts calls.
///
/// The unit type `()` is the observer that does nothing; being generic, it
/// compiles to nothing.
pub trait StepObserver<const I: usize, const O: usize> {
    /// Called once per step, after the weights are drawn and the activations computed.
    fn observe(&mut self, record: &StepRecord<'_, I, O>);
}

impl<const I: usize, const O: usize> StepObserver<I, O> for () {
    #[inline(always)]
    fn observe(&mut self, _record: &StepRecord<'_, I, O>) {}
}

/// One forward pass (Eq. 1, 2): draws w_ij ~ N(μ_ij, σ_ij) for every synapse of every
/// active (non-zero) input and computes a_j = tanh(Σ_i x_i w_ij), the sum running over
/// the active inputs in index order. Inactive inputs' weights are not drawn (module
/// docs).
///
/// The random stream is fixed by this order: active inputs in index order; for each,
/// the raw 32 bits of its `O` weights (output by output), then whatever redraws the
/// sampler's rare slow path needs, output by output.
///
/// `per_input(i, w)` is called once per active input `i` right after its weights
/// `w[j]` = w_ij are drawn (the weights, not x_i·w_ij), so a controller can fold its
/// per-input work into this pass.
///
/// ```
/// use ssrl_nostd::rand_core::SeedableRng;
/// use ssrl_nostd::{network, DefaultRng, Synapses};
///
/// let (mu, sigma) = (Synapses::<3, 2>::splat(0.2), Synapses::<3, 2>::splat(0.5));
/// let mut drawn = Vec::new();
/// let a = network::forward(&mu, &sigma, &[true, false, true], &mut DefaultRng::seed_from_u64(1), |i, w| {
///     drawn.push((i, *w));
/// });
/// assert_eq!(drawn.iter().map(|d| d.0).collect::<Vec<_>>(), [0, 2]); // input 1 is off
/// let sum0 = drawn[0].1[0] + drawn[1].1[0];
/// assert_eq!(a[0], ssrl_nostd::tanh::tanh(sum0));
/// ```
#[inline(always)]
pub fn forward<const I: usize, const O: usize, X: Inputs<I> + ?Sized, R: Rng + ?Sized>(
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
    inputs: &X,
    rng: &mut R,
    mut per_input: impl FnMut(usize, &[f32; O]),
) -> [f32; O] {
    let mut sums = [0.0f32; O];
    for (i, x) in inputs.active() {
        let w = draw(mu, sigma, i, rng);
        for (sum, &w) in sums.iter_mut().zip(&w) {
            // x = 1 for binary inputs: the multiply is folded away, the bits unchanged.
            *sum += x * w;
        }
        per_input(i, &w);
    }
    activations(&sums)
}

/// The active inputs' indices of binary inputs in increasing order, from a bit mask of
/// 32 inputs at a time: an inactive input costs no loop turn. What
/// [`Inputs::active`] walks for `[bool; I]`.
#[derive(Clone, Debug)]
pub struct ActiveInputs<'a, const I: usize> {
    inputs: &'a [bool; I],
    /// The index of bit 0 of `mask`.
    base: usize,
    /// The active inputs among `base..base + 32` not yet returned.
    mask: u32,
}

impl<'a, const I: usize> ActiveInputs<'a, I> {
    /// The active inputs of `inputs`.
    #[inline(always)]
    pub fn new(inputs: &'a [bool; I]) -> Self {
        ActiveInputs {
            inputs,
            base: 0,
            mask: mask_of(inputs, 0),
        }
    }
}

/// Yields `(i, 1.0)`: x_i = 1 for every active binary input.
impl<const I: usize> Iterator for ActiveInputs<'_, I> {
    type Item = (usize, f32);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, f32)> {
        while self.mask == 0 {
            self.base += 32;
            if self.base >= I {
                return None;
            }
            self.mask = mask_of(self.inputs, self.base);
        }
        let i = self.base + self.mask.trailing_zeros() as usize;
        self.mask &= self.mask - 1;
        // Always: the bound lets the caller index without checks.
        (i < I).then_some((i, 1.0))
    }
}

/// Bit k set when input `base + k` is active, k < 32.
#[inline(always)]
pub(crate) fn mask_of<const I: usize>(inputs: &[bool; I], base: usize) -> u32 {
    let chunk = inputs.get(base..I.min(base + 32)).unwrap_or(&[]);
    let mut mask = 0u32;
    let word = |quad: &[bool; 4]| u32::from_le_bytes(quad.map(u8::from));
    // Four bools (bytes of 0 or 1) as one word, b0 | b1 << 8 | b2 << 16 | b3 << 24;
    // × 0x0020_4081 moves b_k to bit 21 + k with no carries, so bits 21..24 are the
    // four inputs in order. Eight at once: the next four's word shifted by 4 (bits 4,
    // 12, 20, 28) go to bits 25..28 by the same multiply, every partial product on a
    // bit of its own (one multiply and one extraction fewer per eight inputs).
    let (octets, rest) = chunk.as_chunks::<8>();
    for (o, &[b0, b1, b2, b3, b4, b5, b6, b7]) in octets.iter().enumerate() {
        let (low, high) = (word(&[b0, b1, b2, b3]), word(&[b4, b5, b6, b7]));
        mask |= (((low + (high << 4)).wrapping_mul(0x0020_4081) >> 21) & 0xff) << (8 * o);
    }
    let (quads, rest) = rest.as_chunks::<4>();
    let base = 8 * octets.len();
    for (q, quad) in quads.iter().enumerate() {
        mask |= ((word(quad).wrapping_mul(0x0020_4081) >> 21) & 0xf) << (base + 4 * q);
    }
    for (bit, &x) in rest.iter().enumerate() {
        mask |= u32::from(x) << (base + 4 * quads.len() + bit);
    }
    mask
}

/// The weights w_ij ~ N(μ_ij, σ_ij) of input `i` (< I), output by output: the raw bits
/// of all `O` first, in one run (the generator's state stays in registers), then the
/// slow path's redraws, if any, output by output.
#[inline(always)]
pub(crate) fn draw<const I: usize, const O: usize, R: Rng + ?Sized>(
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
    i: usize,
    rng: &mut R,
) -> [f32; O] {
    let mut bits = [0u32; O];
    for b in &mut bits {
        *b = rng.next_u32();
    }
    let mut w = [0.0f32; O];
    for (j, (w, &b)) in w.iter_mut().zip(&bits).enumerate() {
        let z = gaussian::standard_normal_from_bits(b, rng);
        *w = mu.columns[j][i] + sigma.columns[j][i] * z;
    }
    w
}

/// a_j = tanh(sum_j) (Eq. 2).
#[inline(always)]
pub(crate) fn activations<const O: usize>(sums: &[f32; O]) -> [f32; O] {
    let mut outputs = [0.0f32; O];
    for (a, &sum) in outputs.iter_mut().zip(sums) {
        *a = tanh::tanh(sum);
    }
    outputs
}
