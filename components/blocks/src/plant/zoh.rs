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
//! [`ZohCache`] keeps the model and the step of the cached matrices; the matrices themselves are
//! the kernels' parameters: a [`torsion_kernels::zoh::Zoh`] of fixed size (TwoMass) or row-major
//! vectors allocated at configure time (NMassChain), stepped by the kernels (`torsion_kernels::zoh`).

use crate::lti::{Method, StateSpace};
use torsion_core::BlockError;
use torsion_kernels::zoh::Zoh;

/// Whether the cached step `hc` may be reused for `h`.
#[inline]
fn same_step(h: f64, hc: f64) -> bool {
    (h - hc).abs() <= 1e-12 * hc
}

/// The continuous model and the step its discrete matrices were computed for.
#[derive(Debug, Clone)]
pub(crate) struct ZohCache {
    ss: Option<StateSpace>,
    h: f64,
}

impl ZohCache {
    pub(crate) fn new() -> Self {
        ZohCache { ss: None, h: f64::NAN }
    }

    /// Install a new continuous model (2 inputs); the next `ensure_*` discretizes it.
    pub(crate) fn set_model(&mut self, ss: StateSpace) {
        debug_assert!(ss.b.ncols() == 2);
        self.ss = Some(ss);
        self.h = f64::NAN;
    }

    /// Discretize into the kernel's fixed matrices `out` for step `h` unless they already are for
    /// `h` (the test is inlined into the step; the discretization is out of line).
    #[inline]
    pub(crate) fn ensure_fixed<const N: usize>(&mut self, h: f64, out: &mut Zoh<N>) -> Result<(), BlockError> {
        if same_step(h, self.h) {
            return Ok(());
        }
        self.discretize_fixed(h, out)
    }

    #[cold]
    #[inline(never)]
    fn discretize_fixed<const N: usize>(&mut self, h: f64, out: &mut Zoh<N>) -> Result<(), BlockError> {
        let d = self.discretize(h)?;
        debug_assert!(d.ad.nrows() == N);
        for i in 0..N {
            for j in 0..N {
                out.ad[i][j] = d.ad[(i, j)];
            }
            for j in 0..2 {
                out.bd[i][j] = d.bd[(i, j)];
            }
        }
        self.h = h;
        Ok(())
    }

    /// Discretize into row-major `ad` (`n × n`) and `bd` (`n × 2`) for step `h` unless they
    /// already are for `h` (as [`ZohCache::ensure_fixed`]).
    #[inline]
    pub(crate) fn ensure_slices(&mut self, h: f64, ad: &mut [f64], bd: &mut [f64]) -> Result<(), BlockError> {
        if same_step(h, self.h) {
            return Ok(());
        }
        self.discretize_slices(h, ad, bd)
    }

    #[cold]
    #[inline(never)]
    fn discretize_slices(&mut self, h: f64, ad: &mut [f64], bd: &mut [f64]) -> Result<(), BlockError> {
        let d = self.discretize(h)?;
        let n = d.ad.nrows();
        for i in 0..n {
            for j in 0..n {
                ad[i * n + j] = d.ad[(i, j)];
            }
            for j in 0..2 {
                bd[i * 2 + j] = d.bd[(i, j)];
            }
        }
        self.h = h;
        Ok(())
    }

    fn discretize(&self, h: f64) -> Result<crate::lti::Discrete, BlockError> {
        let ss = self.ss.as_ref().ok_or_else(|| BlockError::Other("plant stepped before configure".into()))?;
        ss.discretize(h, Method::Zoh)
    }
}
