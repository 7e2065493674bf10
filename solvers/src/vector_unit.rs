//! The vector unit the hot recursions run on, chosen at run time.
//!
//! A crate built for the baseline x86-64 target may use SSE2 only: two doubles per vector
//! instruction, no fused multiply–add. Nearly every x86-64 CPU since 2013 also has AVX2 and
//! FMA: four doubles, and a·b + c in one instruction rounded once. So on x86-64 the
//! recursions that dominate a solve (the Riccati factorisation and solve, the adjoint
//! recursion of the dual residual, the cost gradient at the iterate, the forward simulation,
//! the RK4 sensitivities) are compiled twice, for the
//! baseline and for AVX2 with FMA, and each call takes the AVX2 clone where [`avx2`] says the
//! CPU has both: one cached load and a branch.
//!
//! The clones run the same operations in the same order (the fixed-length row updates and
//! the dot products with their fixed accumulators run four lanes side by side instead of
//! two), but the AVX2 clones of the Riccati recursion, the adjoint, the cost gradient and
//! the simulation fuse their multiply–adds (`kernels::fused_in`): 16 % fewer instructions in the factorisation and
//! 24 % in its solve, and answers that differ from the baseline clones' in the last digits
//! (one rounding where there were two). `solvers/tests/vector_unit.rs` holds the clones to
//! the same statuses and to solutions within 1e-8 of scale of each other, a hundredth of what
//! the golden tests allow against Clarabel. The RK4 sensitivities fuse nothing: their sums
//! keep the roundings of the RK4 map written out. [`use_baseline_only`] gives the baseline's
//! answers on any x86-64 CPU. A build for a target that has AVX2 (`-C target-cpu=native`,
//! docs/generated-crates.md) compiles one clone only, which fuses wherever `kernels::fused`
//! does; other architectures compile one clone for their target.

use core::sync::atomic::{AtomicBool, Ordering};

/// Set by [`use_baseline_only`].
static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Makes every later call in this process take the baseline clones (`true`) or the best the
/// CPU has (`false`, the default). The answers agree to rounding either way; this is for
/// answers that are the same to the bit on every x86-64 CPU, for measuring what a CPU
/// without AVX2 would spend, and for the test that compares the clones
/// (`solvers/tests/vector_unit.rs`).
pub fn use_baseline_only(baseline: bool) {
    BASELINE_ONLY.store(baseline, Ordering::Relaxed);
}

/// Whether the AVX2 clones can run here: an x86-64 CPU with AVX2 and FMA, in a crate built
/// without AVX2 (with it, or elsewhere, there is one clone, already the best, and this is
/// `false`). The standard library detects the features once and caches them.
pub fn avx2_available() -> bool {
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(all(target_arch = "x86_64", not(target_feature = "avx2"))))]
    {
        false
    }
}

/// Whether to take the AVX2 clones: where they can run ([`avx2_available`]), unless
/// [`use_baseline_only`] said otherwise.
#[inline(always)]
pub(crate) fn avx2() -> bool {
    avx2_available() && !BASELINE_ONLY.load(Ordering::Relaxed)
}

/// Defines `$name` to call `$body` (an `#[inline(always)]` method or function of the same
/// signature) in its AVX2 clone when [`avx2`] allows, else in its baseline clone: the two
/// clones differ only in the instructions the compiler may use (see the module's
/// documentation). A method takes `&mut self`; a function, const generics.
macro_rules! dispatch {
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident / $clone:ident => $body:ident
        (&mut self $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?
    ) => {
        $(#[$attr])*
        $vis fn $name(&mut self $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
            if super::vector_unit::avx2() {
                // SAFETY: the CPU has AVX2 and FMA (detected by `avx2`), the features the
                // clone is compiled for.
                return unsafe { self.$clone($($arg),*) };
            }
            self.$body::<false>($($arg),*)
        }

        /// The AVX2 clone of the method above.
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        #[target_feature(enable = "avx2,fma")]
        fn $clone(&mut self $(, $arg: $ty)*) $(-> $ret)? {
            self.$body::<true>($($arg),*)
        }
    };
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident / $clone:ident => $body:ident
        <$(const $g:ident : $gt:ty),* $(,)?>
        ($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)?
    ) => {
        $(#[$attr])*
        $vis fn $name<$(const $g: $gt),*>($($arg: $ty),*) $(-> $ret)? {
            #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
            if super::vector_unit::avx2() {
                // SAFETY: the CPU has AVX2 and FMA (detected by `avx2`), the features the
                // clone is compiled for.
                return unsafe { $clone($($arg),*) };
            }
            $body::<false, $($g),*>($($arg),*)
        }

        /// The AVX2 clone of the function above.
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        #[target_feature(enable = "avx2,fma")]
        $(#[$attr])*
        fn $clone<$(const $g: $gt),*>($($arg: $ty),*) $(-> $ret)? {
            $body::<true, $($g),*>($($arg),*)
        }
    };
}
pub(crate) use dispatch;
