//! The workspaces' allocation: once, zeroed, and every page of it written before the first
//! solve.
//!
//! A large zeroed allocation is mapped lazily by the operating system: each page faults in the
//! first time it is written. Left to the solver, those faults would all land in the first
//! solve (some tens of microseconds for the flagship's vertical MPC, three times its usual
//! cost) — in the control loop, which must not pay for the allocation. Writing one byte per
//! page at construction moves them there.

/// The stride of the writes: the smallest page size of the targets the solvers run on (a
/// larger page is written more than once, which costs nothing that counts).
const PAGE: usize = 4096;

/// A zero `T` built directly on the heap (never on the stack: workspaces of long horizons do
/// not fit a thread's stack comfortably), with every page of it written.
///
/// # Safety
/// The all-zero bit pattern must be a valid value of `T`.
pub(crate) unsafe fn zeroed_box<T>() -> Box<T> {
    // SAFETY: the caller vouches that all zeros is a valid `T`.
    let b = unsafe { Box::<T>::new_zeroed().assume_init() };
    let bytes = Box::into_raw(b).cast::<u8>();
    for offset in (0..size_of::<T>()).step_by(PAGE) {
        // SAFETY: `offset` is inside the allocation of `size_of::<T>()` bytes, which is all
        // zeros; writing a zero byte keeps it so, a valid `T`. Volatile: the compiler knows the
        // allocation is zeroed and would drop a plain store of zero.
        unsafe { bytes.add(offset).write_volatile(0) };
    }
    // SAFETY: the pointer came from `Box::into_raw` of a `Box<T>` above.
    unsafe { Box::from_raw(bytes.cast::<T>()) }
}
