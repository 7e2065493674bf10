//! The vector unit the hot recursions run on, chosen at run time.
//!
//! A crate built for the baseline x86-64 target may use SSE2 only: two doubles per vector
//! instruction. Nearly every x86-64 CPU since 2013 also has AVX2: four. So on x86-64 the
//! recursions that dominate a solve (the Riccati factorisation and solve, the adjoint
//! recursion of the dual residual, the RK4 sensitivities) are compiled twice, for the
//! baseline and for AVX2, and each call takes the AVX2 clone where [`avx2`] says the CPU has
//! it: one cached load and a branch.
//!
//! Both clones perform the same arithmetic, element by element and in the same order (the
//! fixed-length row updates and the dot products with their fixed accumulators only run four
//! lanes side by side instead of two, and no multiply–add is fused, since `kernels::fused` is
//! chosen at compile time), so a solve's answers and iteration counts are the same to the
//! last bit on any x86-64 CPU. A build for a target that has AVX2 (`-C target-cpu=native`,
//! docs/generated-crates.md) compiles one clone only and may also fuse multiply–adds; other
//! architectures compile one clone for their target.

use core::sync::atomic::{AtomicBool, Ordering};

/// Set by [`use_baseline_only`].
static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Makes every later call in this process take the baseline clones (`true`) or the best the
/// CPU has (`false`, the default). The answers are the same either way; this is for measuring
/// what a CPU without AVX2 would spend, and for the test that checks the answers agree to the
/// bit (`solvers/tests/vector_unit.rs`).
pub fn use_baseline_only(baseline: bool) {
    BASELINE_ONLY.store(baseline, Ordering::Relaxed);
}

/// Whether the AVX2 clones can run here: an x86-64 CPU with AVX2, in a crate built without it
/// (with it, or elsewhere, there is one clone, already the best, and this is `false`). The
/// standard library detects the feature once and caches it.
pub fn avx2_available() -> bool {
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    {
        std::arch::is_x86_feature_detected!("avx2")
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
                // SAFETY: the CPU has AVX2 (detected by `avx2`), the one feature the clone
                // is compiled for.
                return unsafe { self.$clone($($arg),*) };
            }
            self.$body($($arg),*)
        }

        /// The AVX2 clone of the method above.
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        #[target_feature(enable = "avx2")]
        fn $clone(&mut self $(, $arg: $ty)*) $(-> $ret)? {
            self.$body($($arg),*)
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
                // SAFETY: the CPU has AVX2 (detected by `avx2`), the one feature the clone
                // is compiled for.
                return unsafe { $clone($($arg),*) };
            }
            $body($($arg),*)
        }

        /// The AVX2 clone of the function above.
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        #[target_feature(enable = "avx2")]
        $(#[$attr])*
        fn $clone<$(const $g: $gt),*>($($arg: $ty),*) $(-> $ret)? {
            $body($($arg),*)
        }
    };
}
pub(crate) use dispatch;
