//! Physical quantities written with units, converted to SI at the boundary.
//!
//! A quantity is a number followed by a unit expression: `"1.65 mm"`,
//! `"145 N m"`, `"7850 kg/m^3"`, `"N/(mm um)"`. Unit expressions are
//! products and quotients of unit symbols with optional integer powers;
//! a space, `*` or `·` multiplies, `/` divides the next factor (or a
//! parenthesised group). Symbols take SI prefixes where that is usual
//! (`mm`, `kN`, `GPa`, `kHz`, `um` or `µm`, `ms`).
//!
//! Dimensions are exponents of kg, m, s and rad. The radian is kept as a
//! dimension of its own so that `"1500 rpm"` cannot be given where a
//! frequency in Hz is meant, nor `"4.5 deg"` where a ratio is meant; the
//! price is that a torsional stiffness is written `N m/rad`.

use std::fmt;

/// Exponents of the base dimensions kg, m, s, rad.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dim {
    pub kg: i8,
    pub m: i8,
    pub s: i8,
    pub rad: i8,
}

impl Dim {
    pub const fn new(kg: i8, m: i8, s: i8, rad: i8) -> Dim {
        Dim { kg, m, s, rad }
    }
    pub const NONE: Dim = Dim::new(0, 0, 0, 0);
    pub const MASS: Dim = Dim::new(1, 0, 0, 0);
    pub const LENGTH: Dim = Dim::new(0, 1, 0, 0);
    pub const TIME: Dim = Dim::new(0, 0, 1, 0);
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 1);
    pub const FREQUENCY: Dim = Dim::new(0, 0, -1, 0);
    pub const ANGULAR_VELOCITY: Dim = Dim::new(0, 0, -1, 1);
    pub const VELOCITY: Dim = Dim::new(0, 1, -1, 0);
    pub const ACCELERATION: Dim = Dim::new(0, 1, -2, 0);
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0);
    pub const TORQUE: Dim = Dim::new(1, 2, -2, 0);
    pub const PRESSURE: Dim = Dim::new(1, -1, -2, 0);
    pub const DENSITY: Dim = Dim::new(1, -3, 0, 0);
    pub const INERTIA: Dim = Dim::new(1, 2, 0, 0);
    /// N/m
    pub const STIFFNESS: Dim = Dim::new(1, 0, -2, 0);
    /// N s/m
    pub const DAMPING: Dim = Dim::new(1, 0, -1, 0);
    /// N m/rad
    pub const TORSIONAL_STIFFNESS: Dim = Dim::new(1, 2, -2, -1);
    /// N m s/rad
    pub const TORSIONAL_DAMPING: Dim = Dim::new(1, 2, -1, -1);

    fn mul(self, o: Dim) -> Dim {
        Dim::new(self.kg + o.kg, self.m + o.m, self.s + o.s, self.rad + o.rad)
    }
    fn powi(self, p: i8) -> Dim {
        Dim::new(self.kg * p, self.m * p, self.s * p, self.rad * p)
    }

    /// A name for messages: a well-known quantity name, or the SI expression.
    pub fn describe(self) -> String {
        let named = [
            (Dim::NONE, "a plain number"),
            (Dim::MASS, "a mass (kg)"),
            (Dim::LENGTH, "a length (m)"),
            (Dim::TIME, "a time (s)"),
            (Dim::ANGLE, "an angle (rad)"),
            (Dim::FREQUENCY, "a frequency (Hz)"),
            (Dim::ANGULAR_VELOCITY, "an angular velocity (rad/s)"),
            (Dim::VELOCITY, "a velocity (m/s)"),
            (Dim::ACCELERATION, "an acceleration (m/s^2)"),
            (Dim::FORCE, "a force (N)"),
            (Dim::TORQUE, "a torque (N m)"),
            (Dim::PRESSURE, "a pressure or modulus (Pa)"),
            (Dim::DENSITY, "a density (kg/m^3)"),
            (Dim::INERTIA, "a moment of inertia (kg m^2)"),
            (Dim::STIFFNESS, "a stiffness (N/m)"),
            (Dim::DAMPING, "a damping coefficient (N s/m)"),
            (Dim::TORSIONAL_STIFFNESS, "a torsional stiffness (N m/rad)"),
            (Dim::TORSIONAL_DAMPING, "a torsional damping (N m s/rad)"),
        ];
        for (d, n) in named {
            if d == self {
                return n.to_string();
            }
        }
        format!("a quantity in {self}")
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (e, sym) in [
            (self.kg, "kg"),
            (self.m, "m"),
            (self.s, "s"),
            (self.rad, "rad"),
        ] {
            match e {
                0 => {}
                1 => parts.push(sym.to_string()),
                _ => parts.push(format!("{sym}^{e}")),
            }
        }
        if parts.is_empty() {
            write!(f, "1")
        } else {
            write!(f, "{}", parts.join(" "))
        }
    }
}

/// Why a quantity string was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UnitError {
    #[error("`{text}` does not start with a number")]
    NoNumber { text: String },
    #[error("unknown unit `{unit}` in `{text}`")]
    UnknownUnit { unit: String, text: String },
    #[error("malformed unit expression `{text}`: {reason}")]
    Malformed { text: String, reason: String },
    #[error("`{text}` is {found}, but {expected} is expected here")]
    WrongDimension {
        text: String,
        found: String,
        expected: String,
    },
}

/// A unit symbol: SI factor and dimension; `prefixable` if SI prefixes apply.
struct Unit {
    sym: &'static str,
    factor: f64,
    dim: Dim,
    prefixable: bool,
}

const PI: f64 = std::f64::consts::PI;

const UNITS: &[Unit] = &[
    Unit {
        sym: "m",
        factor: 1.0,
        dim: Dim::LENGTH,
        prefixable: true,
    },
    Unit {
        sym: "g",
        factor: 1e-3,
        dim: Dim::MASS,
        prefixable: true,
    },
    Unit {
        sym: "t",
        factor: 1e3,
        dim: Dim::MASS,
        prefixable: false,
    },
    Unit {
        sym: "s",
        factor: 1.0,
        dim: Dim::TIME,
        prefixable: true,
    },
    Unit {
        sym: "min",
        factor: 60.0,
        dim: Dim::TIME,
        prefixable: false,
    },
    Unit {
        sym: "h",
        factor: 3600.0,
        dim: Dim::TIME,
        prefixable: false,
    },
    Unit {
        sym: "Hz",
        factor: 1.0,
        dim: Dim::FREQUENCY,
        prefixable: true,
    },
    Unit {
        sym: "N",
        factor: 1.0,
        dim: Dim::FORCE,
        prefixable: true,
    },
    Unit {
        sym: "Nm",
        factor: 1.0,
        dim: Dim::TORQUE,
        prefixable: false,
    },
    Unit {
        sym: "Pa",
        factor: 1.0,
        dim: Dim::PRESSURE,
        prefixable: true,
    },
    Unit {
        sym: "J",
        factor: 1.0,
        dim: Dim::TORQUE,
        prefixable: true,
    },
    Unit {
        sym: "W",
        factor: 1.0,
        dim: Dim::new(1, 2, -3, 0),
        prefixable: true,
    },
    Unit {
        sym: "rad",
        factor: 1.0,
        dim: Dim::ANGLE,
        prefixable: true,
    },
    Unit {
        sym: "deg",
        factor: PI / 180.0,
        dim: Dim::ANGLE,
        prefixable: false,
    },
    Unit {
        sym: "°",
        factor: PI / 180.0,
        dim: Dim::ANGLE,
        prefixable: false,
    },
    Unit {
        sym: "rev",
        factor: 2.0 * PI,
        dim: Dim::ANGLE,
        prefixable: false,
    },
    Unit {
        sym: "rpm",
        factor: 2.0 * PI / 60.0,
        dim: Dim::ANGULAR_VELOCITY,
        prefixable: false,
    },
    Unit {
        sym: "%",
        factor: 0.01,
        dim: Dim::NONE,
        prefixable: false,
    },
    Unit {
        sym: "g0",
        factor: 9.80665,
        dim: Dim::ACCELERATION,
        prefixable: false,
    },
];

const PREFIXES: &[(&str, f64)] = &[
    ("G", 1e9),
    ("M", 1e6),
    ("k", 1e3),
    ("c", 1e-2),
    ("m", 1e-3),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("n", 1e-9),
];

fn lookup_symbol(sym: &str) -> Option<(f64, Dim)> {
    if let Some(u) = UNITS.iter().find(|u| u.sym == sym) {
        return Some((u.factor, u.dim));
    }
    for (p, pf) in PREFIXES {
        if let Some(rest) = sym.strip_prefix(p) {
            if let Some(u) = UNITS.iter().find(|u| u.sym == rest && u.prefixable) {
                return Some((pf * u.factor, u.dim));
            }
        }
    }
    None
}

/// Parses a unit expression (the part after the number) into an SI factor
/// and a dimension. An empty expression is the plain number 1.
pub fn parse_unit(expr: &str) -> Result<(f64, Dim), UnitError> {
    let mut p = UnitParser {
        text: expr,
        chars: expr.char_indices().peekable(),
    };
    let (f, d) = p.product()?;
    p.skip_ws();
    if let Some((i, c)) = p.chars.peek().copied() {
        return Err(UnitError::Malformed {
            text: expr.to_string(),
            reason: format!("unexpected `{c}` at position {}", i + 1),
        });
    }
    Ok((f, d))
}

struct UnitParser<'a> {
    text: &'a str,
    chars: std::iter::Peekable<std::str::CharIndices<'a>>,
}

impl UnitParser<'_> {
    fn skip_ws(&mut self) {
        while matches!(self.chars.peek(), Some((_, c)) if c.is_whitespace()) {
            self.chars.next();
        }
    }

    fn malformed(&self, reason: &str) -> UnitError {
        UnitError::Malformed {
            text: self.text.to_string(),
            reason: reason.to_string(),
        }
    }

    /// product := factor ( (ws | '*' | '·') factor | '/' factor )*
    fn product(&mut self) -> Result<(f64, Dim), UnitError> {
        let mut factor = 1.0;
        let mut dim = Dim::NONE;
        let mut first = true;
        loop {
            self.skip_ws();
            let mut invert = false;
            match self.chars.peek().copied() {
                None | Some((_, ')')) => {
                    if first {
                        return Ok((factor, dim));
                    }
                    break;
                }
                Some((_, '/')) => {
                    self.chars.next();
                    invert = true;
                }
                Some((_, '*')) | Some((_, '·')) => {
                    if first {
                        return Err(self.malformed("an operator before the first unit"));
                    }
                    self.chars.next();
                }
                _ => {}
            }
            self.skip_ws();
            let (f, d) = self.factor()?;
            if invert {
                factor /= f;
                dim = dim.mul(d.powi(-1));
            } else {
                factor *= f;
                dim = dim.mul(d);
            }
            first = false;
        }
        Ok((factor, dim))
    }

    /// factor := ( symbol | '(' product ')' ) ( '^' int )?
    fn factor(&mut self) -> Result<(f64, Dim), UnitError> {
        let (f, d) = match self.chars.peek().copied() {
            Some((_, '(')) => {
                self.chars.next();
                let inner = self.product()?;
                self.skip_ws();
                match self.chars.next() {
                    Some((_, ')')) => inner,
                    _ => return Err(self.malformed("missing `)`")),
                }
            }
            Some(_) => {
                let mut sym = String::new();
                while let Some((_, c)) = self.chars.peek().copied() {
                    if c.is_alphabetic()
                        || c == '%'
                        || c == '°'
                        || c == 'µ'
                        || (c.is_ascii_digit() && sym == "g")
                    {
                        sym.push(c);
                        self.chars.next();
                    } else {
                        break;
                    }
                }
                if sym.is_empty() {
                    let c = self.chars.peek().map(|(_, c)| *c).unwrap_or(' ');
                    return Err(self.malformed(&format!("expected a unit symbol, found `{c}`")));
                }
                lookup_symbol(&sym).ok_or_else(|| UnitError::UnknownUnit {
                    unit: sym.clone(),
                    text: self.text.to_string(),
                })?
            }
            None => return Err(self.malformed("expected a unit after the operator")),
        };
        if let Some((_, '^')) = self.chars.peek().copied() {
            self.chars.next();
            let mut num = String::new();
            if let Some((_, '-')) = self.chars.peek().copied() {
                num.push('-');
                self.chars.next();
            }
            while let Some((_, c)) = self.chars.peek().copied() {
                if c.is_ascii_digit() {
                    num.push(c);
                    self.chars.next();
                } else {
                    break;
                }
            }
            let p: i8 = num
                .parse()
                .map_err(|_| self.malformed("`^` must be followed by an integer power"))?;
            return Ok((f.powi(p as i32), d.powi(p)));
        }
        Ok((f, d))
    }
}

/// Splits `"1.65 mm"` into the number and the unit text. Accepts `1.65mm`.
pub(crate) fn split_number(text: &str) -> Result<(f64, &str), UnitError> {
    let t = text.trim();
    let end = t
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || c == '_'
                || ((c == 'e' || c == 'E')
                    && t[i + 1..]
                        .starts_with(|n: char| n.is_ascii_digit() || n == '-' || n == '+')
                    && i > 0))
        })
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let num: String = t[..end].chars().filter(|&c| c != '_').collect();
    let v: f64 = num.parse().map_err(|_| UnitError::NoNumber {
        text: text.to_string(),
    })?;
    Ok((v, t[end..].trim()))
}

/// Parses `"number unit"` into the SI value and its dimension.
pub fn parse_quantity(text: &str) -> Result<(f64, Dim), UnitError> {
    let (v, unit) = split_number(text)?;
    let (f, d) = parse_unit(unit).map_err(|e| match e {
        UnitError::UnknownUnit { unit, .. } => UnitError::UnknownUnit {
            unit,
            text: text.to_string(),
        },
        UnitError::Malformed { reason, .. } => UnitError::Malformed {
            text: text.to_string(),
            reason,
        },
        other => other,
    })?;
    Ok((v * f, d))
}

/// Parses a quantity and checks it has the expected dimension; returns SI.
pub fn parse_as(text: &str, expected: Dim) -> Result<f64, UnitError> {
    let (v, d) = parse_quantity(text)?;
    if d != expected {
        return Err(UnitError::WrongDimension {
            text: text.to_string(),
            found: d.describe(),
            expected: expected.describe(),
        });
    }
    Ok(v)
}

/// Parses a vector written as numbers followed by one unit: `"0 0 1200 mm"`
/// or `"[0, 0, 1200] mm"`.
pub fn parse_vector(text: &str) -> Result<(Vec<f64>, Dim), UnitError> {
    let t = text.trim();
    let (nums, unit): (&str, &str) = if let Some(rest) = t.strip_prefix('[') {
        match rest.find(']') {
            Some(close) => (&rest[..close], rest[close + 1..].trim()),
            None => {
                return Err(UnitError::Malformed {
                    text: text.to_string(),
                    reason: "missing `]`".into(),
                });
            }
        }
    } else {
        // The numbers run until the first token that does not parse as one.
        let mut end = 0;
        for tok in t.split_whitespace() {
            if tok.trim_end_matches(',').parse::<f64>().is_ok() {
                end = t[end..]
                    .find(tok)
                    .map(|i| end + i + tok.len())
                    .unwrap_or(end);
            } else {
                break;
            }
        }
        (&t[..end], t[end..].trim())
    };
    let mut values = Vec::new();
    for tok in nums
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
    {
        values.push(tok.parse::<f64>().map_err(|_| UnitError::NoNumber {
            text: text.to_string(),
        })?);
    }
    if values.is_empty() {
        return Err(UnitError::NoNumber {
            text: text.to_string(),
        });
    }
    let (f, d) = parse_unit(unit).map_err(|e| match e {
        UnitError::UnknownUnit { unit, .. } => UnitError::UnknownUnit {
            unit,
            text: text.to_string(),
        },
        UnitError::Malformed { reason, .. } => UnitError::Malformed {
            text: text.to_string(),
            reason,
        },
        other => other,
    })?;
    Ok((values.into_iter().map(|v| v * f).collect(), d))
}
