//! Step-size-cached zero-order-hold discretization for the linear plants.
//!
//! A plant keeps its continuous model `ẋ = A x + B u` (built in `configure`) and
//! discretizes it by [`crate::lti::StateSpace::discretize`] with
//! [`crate::lti::Method::Zoh`] (augmented matrix exponential): for an input held
//! over the step this is the exact solution, whatever `h`. The discrete matrices
//! are recomputed only when the step size changes: `h` is taken as unchanged when
//! `|h − h_cached| ≤ 1e-12·h_cached` (a master computing `h = t_{k+1} − t_k` gets
//! last-bit differences; using the cached matrices then is a relative timing
//! error of 1e-12, far below round-off accumulation). After that the step loop
//! only reads the stored matrices and does not allocate.
//!
//! - [`FixedZoh`]: `N` states, two inputs, matrices in fixed-size arrays (TwoMass);
//! - [`DynZoh`]: run-time size, matrices in vectors allocated at configure time (NMassChain).

use crate::lti::{Method, StateSpace};
use torsion_core::BlockError;

/// Whether the cached step `hc` may be reused for `h`.
#[inline]
fn same_step(h: f64, hc: f64) -> bool {
    (h - hc).abs() <= 1e-12 * hc
}

/// ZOH matrices of an `N`-state, 2-input model in fixed-size arrays.
#[derive(Debug, Clone)]
pub(crate) struct FixedZoh<const N: usize> {
    ss: Option<StateSpace>,
    h: f64,
    ad: [[f64; N]; N],
    bd: [[f64; 2]; N],
}

impl<const N: usize> FixedZoh<N> {
    pub(crate) fn new() -> Self {
        FixedZoh { ss: None, h: f64::NAN, ad: [[0.0; N]; N], bd: [[0.0; 2]; N] }
    }

    /// Install a new continuous model; the next [`FixedZoh::ensure`] discretizes it.
    pub(crate) fn set_model(&mut self, ss: StateSpace) {
        debug_assert!(ss.states() == N && ss.b.ncols() == 2);
        self.ss = Some(ss);
        self.h = f64::NAN;
    }

    /// Discretize for step `h` unless the cached matrices already are for `h` (the test is
    /// inlined into the step; the discretization is out of line).
    #[inline]
    pub(crate) fn ensure(&mut self, h: f64) -> Result<(), BlockError> {
        if same_step(h, self.h) {
            return Ok(());
        }
        self.discretize(h)
    }

    #[cold]
    #[inline(never)]
    fn discretize(&mut self, h: f64) -> Result<(), BlockError> {
        let ss = self.ss.as_ref().ok_or_else(|| BlockError::Other("plant stepped before configure".into()))?;
        let d = ss.discretize(h, Method::Zoh)?;
        for i in 0..N {
            for j in 0..N {
                self.ad[i][j] = d.ad[(i, j)];
            }
            for j in 0..2 {
                self.bd[i][j] = d.bd[(i, j)];
            }
        }
        self.h = h;
        Ok(())
    }

    /// `x ← Ad x + Bd u`.
    #[inline]
    pub(crate) fn advance(&self, x: &mut [f64; N], u: [f64; 2]) {
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = self.bd[i][0] * u[0] + self.bd[i][1] * u[1];
            for (a, xj) in self.ad[i].iter().zip(x.iter()) {
                s += a * xj;
            }
            *yi = s;
        }
        *x = y;
    }
}

/// ZOH matrices of a model whose size is known at run time (row-major vectors).
#[derive(Debug, Clone, Default)]
pub(crate) struct DynZoh {
    ss: Option<StateSpace>,
    n: usize,
    h: f64,
    ad: Vec<f64>,
    bd: Vec<f64>,
    scratch: Vec<f64>,
}

impl DynZoh {
    /// Install a new continuous model with 2 inputs; allocates the matrix storage.
    pub(crate) fn set_model(&mut self, ss: StateSpace) {
        debug_assert!(ss.b.ncols() == 2);
        self.n = ss.states();
        self.ad = vec![0.0; self.n * self.n];
        self.bd = vec![0.0; self.n * 2];
        self.scratch = vec![0.0; self.n];
        self.ss = Some(ss);
        self.h = f64::NAN;
    }

    /// Discretize for step `h` unless the cached matrices already are for `h` (as
    /// [`FixedZoh::ensure`]).
    #[inline]
    pub(crate) fn ensure(&mut self, h: f64) -> Result<(), BlockError> {
        if same_step(h, self.h) {
            return Ok(());
        }
        self.discretize(h)
    }

    #[cold]
    #[inline(never)]
    fn discretize(&mut self, h: f64) -> Result<(), BlockError> {
        let ss = self.ss.as_ref().ok_or_else(|| BlockError::Other("plant stepped before configure".into()))?;
        let d = ss.discretize(h, Method::Zoh)?;
        let n = self.n;
        for i in 0..n {
            for j in 0..n {
                self.ad[i * n + j] = d.ad[(i, j)];
            }
            for j in 0..2 {
                self.bd[i * 2 + j] = d.bd[(i, j)];
            }
        }
        self.h = h;
        Ok(())
    }

    /// `x ← Ad x + Bd u` (`x.len()` must be the model size).
    pub(crate) fn advance(&mut self, x: &mut [f64], u: [f64; 2]) {
        let n = self.n;
        for (i, yi) in self.scratch.iter_mut().enumerate() {
            let row = &self.ad[i * n..(i + 1) * n];
            let mut s = self.bd[i * 2] * u[0] + self.bd[i * 2 + 1] * u[1];
            for (a, xj) in row.iter().zip(x.iter()) {
                s += a * xj;
            }
            *yi = s;
        }
        x.copy_from_slice(&self.scratch);
    }
}
