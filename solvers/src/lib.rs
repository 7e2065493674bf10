//! The problem-independent solver code of mpcgen: the stage-wise quadratic program every
//! generated solver forms, and its primal-dual interior-point solver.
//!
//! The QP, in the inputs `u_0 … u_{N-1}` only (the states are eliminated — condensed — by the
//! dynamics `x_{k+1} = A_k x_k + B_k u_k + c_k`, `x_0` given):
//!
//! ```text
//! minimise  Σ_k ½ x_kᵀQ_k x_k + u_kᵀS_k x_k + ½ u_kᵀR_k u_k + q_kᵀx_k + r_kᵀu_k
//!           + ½ x_NᵀQ_N x_N + q_Nᵀx_N + Σ_rows (l1·s + l2·s²)
//! subject to lo − s_lo ≤ Cx x_k + Cu u_k ≤ hi + s_hi  for every row of every stage,
//!            s ≥ 0 (soft rows only; hard rows have no slack)
//! ```
//!
//! The solver is a primal-dual interior-point method with Mehrotra's predictor–corrector. Every
//! inequality row touches one stage, so the Newton system never forms the condensed constraint
//! matrix: the barrier weights are added to the stage Hessians, and the Newton system is solved
//! either by a Riccati recursion over the stages or through the condensed normal matrix, built by
//! a backward recursion over the dynamics (`P_k = W_k + A_kᵀP_{k+1}A_k`) and factorised by a
//! dense Cholesky. The slacks of soft rows are eliminated analytically row by row. Sizes are
//! const generics, fixed when the generated crate instantiates them; only the constructors
//! (`boxed`) and the JSON dump allocate, never a solve. The solve path needs nothing of `std`
//! but `f64::sqrt` and `f64::powi`, which `core` lacks on stable Rust; that, the boxed
//! constructors and the dump (`std::io`) are why the crate is not `#![no_std]`.
//!
//! Linear problems may instead be solved by the dual active-set method ([`active_set`], in the
//! manner of DAQP) on the same QP: the condensed Hessian factorised once per solve (or reused
//! while unchanged), the working set's LDLᵀ factor updated row by row, soft rows exact (L1 as a
//! bounded multiplier, L2 as a regularised row), hot-started along the closed loop from the
//! previous working set shifted by a stage; its constraints ([`active_set_rows`]), Hessian
//! ([`active_set_hessian`]), working-set factor ([`active_set_factor`]), iteration steps
//! ([`active_set_steps`]), start ([`active_set_start`]) and certificate of infeasibility
//! from diverging multipliers ([`active_set_ray`]) are one module each.
//!
//! One concept per module: the problem data ([`data`]), the settings and the status, the
//! iterate of the inequality rows ([`iterate`]) and its starting point ([`initialise`]), the
//! rows ([`rows`]), the residuals ([`residuals`]), the Newton system ([`newton`], solved by
//! [`riccati`] or [`condensed`]), the step ([`step`]), the method's loop ([`ipm`]), what a certificate of
//! infeasibility says ([`certificate`]), the dense kernels ([`kernels`]) and the vector unit they run on
//! ([`vector_unit`]: AVX2 clones of the hot recursions, chosen at run time); besides, the nonlinear method built on it — multiple shooting,
//! real-time iterations and full SQP — generic over the problem ([`sqp`]), what forms the QP of
//! a spec's least-squares costs and rows ([`least_squares`]), the recovery that relaxes hard
//! rows on states when they cannot all hold ([`relax`]), the QP dump ([`qp_json`]) and the
//! helpers the spec's expressions call ([`support`]).
//!
//! This code is written, linted, tested and benchmarked once, here, and `mpcgen generate` embeds
//! every file of this crate's `src/` byte for byte (after a generated-file header) in each
//! generated crate, as its module `solvers`: this file becomes `src/solvers.rs`, the others
//! `src/solvers/*.rs`. A generated crate therefore depends on nothing of mpcgen. For the same
//! text to compile in both places, the modules name one another relatively (`super::…`), never
//! through `crate::`, and this file holds nothing that only a crate root may hold.
//!
//! The compiler splits a crate into codegen units by module, and a call between units is not
//! inlined unless the callee is `#[inline]`; the small functions that the solve path calls
//! from other modules (kernels, rows, the step, the linearisation helpers) are marked so,
//! which keeps the speed the solver had as one module.
#![warn(missing_docs)]
#![allow(clippy::too_many_arguments)]
// The numerical kernels index several fixed-size arrays in lockstep.
#![allow(clippy::needless_range_loop)]

pub mod active_set;
pub mod active_set_factor;
pub mod active_set_hessian;
pub mod active_set_ray;
pub mod active_set_rows;
pub mod active_set_start;
pub mod active_set_steps;
pub mod certificate;
pub mod condensed;
pub mod data;
pub mod initialise;
pub mod ipm;
pub mod iterate;
pub mod kernels;
pub mod lagrangian;
pub mod least_squares;
pub mod newton;
pub mod polish;
pub mod qp_json;
pub mod relax;
pub mod residuals;
pub mod riccati;
pub mod rows;
pub mod sensitivity;
pub mod settings;
pub mod simple_bounds;
pub mod sqp;
pub mod status;
pub mod step;
pub mod support;
pub mod vector_unit;
pub(crate) mod workspace;

pub use active_set::ActiveSet;
pub use active_set_rows::RowSide;
pub use certificate::{Conflict, Conflicts};
pub use data::StageQp;
pub use ipm::Ipm;
pub use settings::QpSettings;
pub use status::QpStatus;
