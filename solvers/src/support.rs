//! Helpers the generated expressions call.

/// The smaller of `a` and `b` (`a` when equal), for any ordered number type.
pub fn min<D: PartialOrd>(a: D, b: D) -> D {
    if b < a { b } else { a }
}

/// The larger of `a` and `b` (`a` when equal), for any ordered number type.
pub fn max<D: PartialOrd>(a: D, b: D) -> D {
    if b > a { b } else { a }
}
