//! The built-in functions of the expression language.

use num_dual::DualNum;

/// A built-in function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `asin(x)`
    Asin,
    /// `acos(x)`
    Acos,
    /// `atan(x)`
    Atan,
    /// `atan2(y, x)`
    Atan2,
    /// `sqrt(x)`
    Sqrt,
    /// `exp(x)`
    Exp,
    /// `ln(x)`
    Ln,
    /// `abs(x)`
    Abs,
    /// `min(a, b)`
    Min,
    /// `max(a, b)`
    Max,
}

/// Every built-in function with its name, in the order they are documented.
pub const FUNCTIONS: [(&str, Func); 13] = [
    ("sin", Func::Sin),
    ("cos", Func::Cos),
    ("tan", Func::Tan),
    ("asin", Func::Asin),
    ("acos", Func::Acos),
    ("atan", Func::Atan),
    ("atan2", Func::Atan2),
    ("sqrt", Func::Sqrt),
    ("exp", Func::Exp),
    ("ln", Func::Ln),
    ("abs", Func::Abs),
    ("min", Func::Min),
    ("max", Func::Max),
];

impl Func {
    /// The function of a name, if there is one.
    pub fn lookup(name: &str) -> Option<Func> {
        FUNCTIONS.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }

    /// The function's name as written in specs.
    pub fn name(self) -> &'static str {
        FUNCTIONS
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("?", |(n, _)| n)
    }

    /// How many arguments the function takes.
    pub fn arity(self) -> usize {
        match self {
            Func::Atan2 | Func::Min | Func::Max => 2,
            _ => 1,
        }
    }

    /// The function at `a` (and `b`, its second argument if it takes two; ignored otherwise),
    /// over any number type of num-dual or plain `f64`: the one definition the compiler's
    /// evaluation and its derivative tape share, and that emitted code mirrors
    /// ([`Func::rust_call`]).
    pub fn apply<D: DualNum<Primitive = f64> + Copy>(self, a: D, b: D) -> D {
        match self {
            Func::Sin => a.sin(),
            Func::Cos => a.cos(),
            Func::Tan => a.tan(),
            Func::Asin => a.asin(),
            Func::Acos => a.acos(),
            Func::Atan => a.atan(),
            Func::Atan2 => a.atan2(b),
            Func::Sqrt => a.sqrt(),
            Func::Exp => a.exp(),
            Func::Ln => a.ln(),
            Func::Abs => a.abs(),
            Func::Min => {
                if b < a {
                    b
                } else {
                    a
                }
            }
            Func::Max => {
                if b > a {
                    b
                } else {
                    a
                }
            }
        }
    }

    /// The Rust code of a call: `receiver` is the first argument as a method receiver
    /// (parenthesised where needed), `first` and `second` the arguments as written inside a
    /// call (`second` unused by one-argument functions).
    pub fn rust_call(self, receiver: &str, first: &str, second: &str) -> String {
        match self {
            Func::Atan2 => format!("{receiver}.atan2({second})"),
            Func::Min => format!("crate::solvers::support::min({first}, {second})"),
            Func::Max => format!("crate::solvers::support::max({first}, {second})"),
            f => format!("{receiver}.{}()", f.name()),
        }
    }

    /// All function names, comma-separated, for help texts.
    pub fn all_names() -> String {
        FUNCTIONS
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    }
}
