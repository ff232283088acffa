//! A Sobol sequence in up to ten dimensions (Gray-code construction, Joe–Kuo direction
//! numbers), for the global stage: deterministic, and every block of 2^k points fills each
//! one-dimensional projection evenly.

/// Primitive polynomials (degree s, coefficients a) and initial direction numbers m of
/// dimensions 2–10 (Joe and Kuo, new-joe-kuo-6.21201); dimension 1 is van der Corput.
const DIRECTIONS: [(u32, u32, &[u32]); 9] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
];

const BITS: usize = 32;

/// The first `n` points of the `dims`-dimensional Sobol sequence in \[0, 1)^dims, the point
/// at the origin included (dimensionless coordinates, unscrambled: those of
/// `scipy.stats.qmc.Sobol(dims, scramble=False)`).
///
/// # Panics
///
/// If `dims` is not 1 to 10.
pub fn sobol(n: usize, dims: usize) -> Vec<Vec<f64>> {
    assert!(
        (1..=DIRECTIONS.len() + 1).contains(&dims),
        "1 to 10 dimensions"
    );
    let v: Vec<[u32; BITS]> = (0..dims).map(direction_numbers).collect();
    let mut x = vec![0u32; dims];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        out.push(x.iter().map(|&b| b as f64 / 4294967296.0).collect());
        // Gray code: flip the direction number of the lowest zero bit of i.
        let c = (!i).trailing_zeros() as usize;
        if c < BITS {
            for (xd, vd) in x.iter_mut().zip(&v) {
                *xd ^= vd[c];
            }
        }
    }
    out
}

fn direction_numbers(d: usize) -> [u32; BITS] {
    let mut v = [0u32; BITS];
    if d == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (BITS - 1 - k);
        }
        return v;
    }
    let (s, a, m) = DIRECTIONS[d - 1];
    let s = s as usize;
    for k in 0..s.min(BITS) {
        v[k] = m[k] << (BITS - 1 - k);
    }
    for k in s..BITS {
        let mut w = v[k - s] ^ (v[k - s] >> s);
        for i in 1..s {
            if (a >> (s - 1 - i)) & 1 == 1 {
                w ^= v[k - i];
            }
        }
        v[k] = w;
    }
    v
}
