//! Inputs for the fuzz-style tests of the file parsers (model files, parameters files): bytes
//! drawn at random, and valid files with a few mutations each, from a seeded generator, so
//! that every run of `cargo test` checks the same cases on stable Rust (a failure prints the
//! case and its input, which reproduces it).
//!
//! The mutations are those a hand or a broken tool makes: a value replaced by an extreme or
//! ill-typed one (`nan`, `1e999`, `-1`, `9223372036854775807`, `"x"`, `[]`, …), a key
//! renamed or its table changed, lines deleted, duplicated, swapped or inserted (table
//! headers, tags, stray brackets and quotes), bytes flipped, inserted or deleted (including
//! bytes that are not UTF-8), and the text cut short.

/// A small seeded generator (SplitMix64): the same sequence for the same seed everywhere.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator with this seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A whole number in `0..n` (`n ≥ 1`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// An element of `items` (not empty).
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Values that a mutation writes after a key's `=`: extreme, non-finite, negative, zero,
/// ill-typed and malformed ones.
pub const VALUES: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "-0.0",
    "-1",
    "1",
    "1e-12",
    "1e-300",
    "5e-324",
    "1e308",
    "1.7976931348623157e308",
    "1e999",
    "-1e999",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "1000000000",
    "100000000",
    "1000001",
    "1e9",
    "0x10",
    "0o7",
    "0b1",
    "1_000",
    "1__0",
    "01",
    ".5",
    "5.",
    "1e",
    "--1",
    "\"x\"",
    "\"\"",
    "'3'",
    "\"\"\"a\nb\"\"\"",
    "true",
    "1979-05-27T07:32:00Z",
    "[]",
    "[1, 2]",
    "[1, 2, 3, 4]",
    "[nan, 0, 0]",
    "[1e999, 0, 0]",
    "[\"a\", 0, 0]",
    "[[1], 2, 3]",
    "{}",
    "{ kind = \"standard\" }",
    "[",
    "]",
    "\"",
    "",
];

/// Lines that a mutation inserts: table headers, tags, stray syntax.
pub const LINES: &[&str] = &[
    "[controller]",
    "[integrator]",
    "[masses]",
    "[lengths]",
    "[[controller]]",
    "[controller.kind]",
    "kind = \"standard\"",
    "kind = \"rk4\"",
    "kind = \"dopri\"",
    "kind = \"euler\"",
    "kind = \"semi-implicit\"",
    "kind = \"ilqr\"",
    "kind = 3",
    "dt = 1e-12",
    "dt = 0.2",
    "rtol = 0",
    "steps = 0",
    "steps = 9223372036854775807",
    "steps = -1",
    "horizon = 1e9",
    "gravity = -9.81",
    "a.b.c = 1",
    "= 1",
    "x =",
    "[",
    "]",
    "\"",
    "'''",
    "\"\"\"",
    "#",
    "\u{0}",
    "\u{feff}",
    "q0 = [0, 0, 0]",
    "dq0 = [0, 0]",
];

/// Bytes that a mutation inserts: syntax, whitespace, and bytes that are not UTF-8.
const BYTES: &[u8] = b"[]{}=\"'#.,\n\r\t 0-+e\\\x00\x7f\x80\xbf\xc3\xe2\xf0\xff";

fn lines(text: &[u8]) -> Vec<Vec<u8>> {
    text.split(|b| *b == b'\n').map(<[u8]>::to_vec).collect()
}

fn join(lines: &[Vec<u8>]) -> Vec<u8> {
    lines.join(&b'\n')
}

/// Random bytes of length `0..max_len`: uniform bytes, or a mix of syntax bytes, [`VALUES`]
/// and [`LINES`] (which parse further before they fail).
pub fn arbitrary_bytes(rng: &mut Rng, max_len: usize) -> Vec<u8> {
    let len = rng.below(max_len + 1);
    let mut out = Vec::with_capacity(len + 16);
    if rng.below(2) == 0 {
        while out.len() < len {
            out.push(rng.next_u64() as u8);
        }
        return out;
    }
    while out.len() < len {
        match rng.below(4) {
            0 => out.push(*rng.pick(BYTES)),
            1 => out.extend_from_slice(rng.pick(VALUES).as_bytes()),
            2 => {
                out.extend_from_slice(rng.pick(LINES).as_bytes());
                out.push(b'\n');
            }
            _ => out.push(b'a' + (rng.below(26) as u8)),
        }
    }
    out
}

/// `valid` with 1–3 random mutations, using `keys` (the format's key names, say) when a
/// mutation renames a key.
pub fn mutate(rng: &mut Rng, valid: &[u8], keys: &[&str]) -> Vec<u8> {
    let mut text = valid.to_vec();
    for _ in 0..1 + rng.below(3) {
        text = mutate_once(rng, &text, keys);
    }
    text
}

fn mutate_once(rng: &mut Rng, text: &[u8], keys: &[&str]) -> Vec<u8> {
    let mut ls = lines(text);
    let n = ls.len();
    let i = rng.below(n);
    let eq = |l: &[u8]| l.iter().position(|b| *b == b'=');
    match rng.below(14) {
        // A value replaced.
        0..=4 => {
            let with_eq: Vec<usize> = (0..n).filter(|&k| eq(&ls[k]).is_some()).collect();
            if let Some(&k) = with_eq.get(rng.below(with_eq.len().max(1))) {
                let at = eq(&ls[k]).unwrap_or(0);
                ls[k].truncate(at + 1);
                ls[k].push(b' ');
                ls[k].extend_from_slice(rng.pick(VALUES).as_bytes());
            }
        }
        // A key renamed.
        5 => {
            let with_eq: Vec<usize> = (0..n).filter(|&k| eq(&ls[k]).is_some()).collect();
            if let Some(&k) = with_eq.get(rng.below(with_eq.len().max(1))) {
                let at = eq(&ls[k]).unwrap_or(0);
                let mut l = if keys.is_empty() || rng.below(4) == 0 {
                    b"unknown_key ".to_vec()
                } else {
                    format!("{} ", rng.pick(keys)).into_bytes()
                };
                l.extend_from_slice(&ls[k][at..]);
                ls[k] = l;
            }
        }
        // A line deleted, duplicated, swapped or inserted.
        6 => {
            ls.remove(i);
        }
        7 => {
            let l = ls[i].clone();
            ls.insert(rng.below(n + 1), l);
        }
        8 => ls.swap(i, rng.below(n)),
        9 => ls.insert(rng.below(n + 1), rng.pick(LINES).as_bytes().to_vec()),
        // Bytes flipped, inserted, deleted; the text cut short.
        10 => {
            let mut t = join(&ls);
            if !t.is_empty() {
                let k = rng.below(t.len());
                t[k] = rng.next_u64() as u8;
            }
            return t;
        }
        11 => {
            let mut t = join(&ls);
            let k = rng.below(t.len() + 1);
            for _ in 0..1 + rng.below(4) {
                t.insert(k, *rng.pick(BYTES));
            }
            return t;
        }
        12 => {
            let mut t = join(&ls);
            if !t.is_empty() {
                let k = rng.below(t.len());
                let len = 1 + rng.below(16.min(t.len() - k));
                t.drain(k..k + len);
            }
            return t;
        }
        _ => {
            let mut t = join(&ls);
            t.truncate(rng.below(t.len() + 1));
            return t;
        }
    }
    join(&ls)
}

/// Whether an error message names a line (`line 3`) or a key (`` key `steps` `` or a
/// backquoted field such as toml's `` missing field `q0` ``).
pub fn names_line_or_key(message: &str) -> bool {
    let line = message.match_indices("line ").any(|(i, m)| {
        message[i + m.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    });
    line || message.contains("key `") || message.contains("field `")
}

/// `bytes` printable in a failure message (UTF-8 where it is, escapes elsewhere).
pub fn show(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).escape_debug().to_string()
}

/// What a fuzz test checks of one input: `Ok(true)` accepted, `Ok(false)` refused properly,
/// `Err` a description of what is wrong (the test fails with it).
pub type Check<'a> = &'a dyn Fn(&str, &[u8]) -> Result<bool, String>;

/// Runs `check` on `n` random byte strings of at most `max_len` bytes from `seed`; panics
/// with the first failure.
pub fn random_cases(seed: u64, n: usize, max_len: usize, check: Check<'_>) {
    let mut rng = Rng::new(seed);
    for i in 0..n {
        let bytes = arbitrary_bytes(&mut rng, max_len);
        if let Err(e) = check(&format!("random case {i}"), &bytes) {
            panic!("{e}");
        }
    }
}

/// Runs `check` on `n` mutations (by [`mutate`] with `keys`) of the `valid` texts, taken in
/// turn, from `seed`; panics with the first failure and returns how many were accepted.
pub fn mutation_cases(
    seed: u64,
    n: usize,
    valid: &[&str],
    keys: &[&str],
    check: Check<'_>,
) -> usize {
    let mut rng = Rng::new(seed);
    let mut accepted = 0;
    for i in 0..n {
        let bytes = mutate(&mut rng, valid[i % valid.len()].as_bytes(), keys);
        match check(&format!("mutation case {i}"), &bytes) {
            Ok(ok) => accepted += usize::from(ok),
            Err(e) => panic!("{e}"),
        }
    }
    accepted
}
