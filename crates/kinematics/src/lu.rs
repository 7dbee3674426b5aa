//! Dense LU factorisation with partial pivoting for the small square blocks
//! of the pose solve (a closed-form placement is 6 × 6, a Newton component
//! of two bodies 12 × 12): row-major storage, in-place solves, no
//! allocation per solve.

/// `P A = L U` of a square matrix, `L` unit lower triangular, both stored
/// in place of `A` (row-major); `piv[k]` is the row swapped with row `k` at
/// step `k`.
#[derive(Debug, Clone)]
pub(crate) struct SmallLu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
    /// Smallest and largest |U_kk|.
    pivots: (f64, f64),
}

impl SmallLu {
    /// Factorises the row-major `n × n` matrix `a` (`a.len() == n²`).
    pub(crate) fn new(n: usize, mut a: Vec<f64>) -> SmallLu {
        debug_assert_eq!(a.len(), n * n);
        let mut piv = vec![0; n];
        // One or two bodies: the order a constant at these call sites, so
        // the compiler unrolls the same operations in the same order.
        let (mn, mx, mut finite) = match n {
            6 => eliminate(6, &mut a, &mut piv),
            12 => eliminate(12, &mut a, &mut piv),
            _ => eliminate(n, &mut a, &mut piv),
        };
        // A non-finite entry anywhere in L or U makes every solve useless.
        finite &= a.iter().all(|x| x.is_finite());
        SmallLu {
            n,
            a,
            piv,
            pivots: (if finite { mn } else { f64::NAN }, mx),
        }
    }

    /// Whether the smallest pivot is at most `ratio` times the largest, or
    /// the factors hold a non-finite number: a singular matrix for the
    /// solver's purposes.
    pub(crate) fn is_singular(&self, ratio: f64) -> bool {
        let (mn, mx) = self.pivots;
        mn.is_nan() || mn <= ratio * mx
    }

    /// Order of the matrix.
    pub(crate) fn order(&self) -> usize {
        self.n
    }

    /// Solves `A x = b` in place (`b.len() == n`).
    pub(crate) fn solve(&self, b: &mut [f64]) {
        debug_assert_eq!(b.len(), self.n);
        // As in `new`: orders 6 and 12 with the order a constant.
        match (self.n, b.len()) {
            (6, 6) => substitute(6, &self.a, &self.piv, b),
            (12, 12) => substitute(12, &self.a, &self.piv, b),
            (n, _) => substitute(n, &self.a, &self.piv, b),
        }
    }
}

/// Solves `L U x = P b` in place by the factors of [`eliminate`]: the row
/// swaps, forward substitution with the unit `L`, back substitution with
/// `U`.
#[inline(always)]
fn substitute(n: usize, a: &[f64], piv: &[usize], b: &mut [f64]) {
    let (a, b) = (&a[..n * n], &mut b[..n]);
    for (k, &p) in piv.iter().enumerate() {
        if p != k {
            b.swap(k, p);
        }
    }
    for i in 1..n {
        let row = &a[i * n..i * n + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
        b[i] -= s;
    }
    for i in (0..n).rev() {
        let row = &a[i * n + i + 1..(i + 1) * n];
        let s: f64 = row.iter().zip(&b[i + 1..]).map(|(u, x)| u * x).sum();
        b[i] = (b[i] - s) / a[i * n + i];
    }
}

/// Gaussian elimination with partial pivoting of the row-major `n × n`
/// matrix `a` in place (`L` below the diagonal, `U` on and above it), the
/// row swaps into `piv`; returns the smallest and largest |U_kk| and
/// whether every pivot was finite.
#[inline(always)]
fn eliminate(n: usize, a: &mut [f64], piv: &mut [usize]) -> (f64, f64, bool) {
    let mut mn = f64::INFINITY;
    let mut mx = 0.0_f64;
    let mut finite = true;
    for k in 0..n {
        let (p, best) =
            (k..n)
                .map(|i| (i, a[i * n + k].abs()))
                .fold(
                    (k, -1.0_f64),
                    |(bi, bv), (i, v)| if v > bv { (i, v) } else { (bi, bv) },
                );
        let p = if best < 0.0 { k } else { p };
        piv[k] = p;
        if p != k {
            let (top, bottom) = a.split_at_mut(p * n);
            top[k * n..(k + 1) * n].swap_with_slice(&mut bottom[..n]);
        }
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let pivot_row = &top[k * n..];
        let d = pivot_row[k];
        mn = mn.min(d.abs());
        mx = mx.max(d.abs());
        if d == 0.0 || !d.is_finite() {
            finite &= d.is_finite();
            continue;
        }
        for row in bottom.chunks_exact_mut(n) {
            let l = row[k] / d;
            row[k] = l;
            if l != 0.0 {
                for (x, y) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *x -= l * y;
                }
            }
        }
    }
    (mn, mx, finite)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// `A x = b` solved by the factor reproduces `b`, whatever the row
        /// order (pivoting), for well-conditioned random matrices.
        #[test]
        fn solves_reproduce_the_right_hand_side(
            n in 1usize..14,
            seed in proptest::collection::vec(-1.0..1.0_f64, 14 * 14 + 14),
        ) {
            // Diagonally dominant after a row rotation: pivoting needed.
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = seed[i * 14 + j];
                }
                a[i * n + (i + 1) % n] += 2.0 * n as f64 * if i % 2 == 0 { 1.0 } else { -1.0 };
            }
            let b: Vec<f64> = seed[14 * 14..14 * 14 + n].to_vec();
            let lu = SmallLu::new(n, a.clone());
            prop_assert!(!lu.is_singular(1e-12));
            prop_assert_eq!(lu.order(), n);
            let mut x = b.clone();
            lu.solve(&mut x);
            for i in 0..n {
                let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
                prop_assert!((ax - b[i]).abs() < 1e-12 * (1.0 + 2.0 * n as f64), "row {}: {} against {}", i, ax, b[i]);
            }
        }
    }

    #[test]
    fn the_unrolled_orders_give_the_general_code_bit_for_bit() {
        // Orders 6 and 12 take copies specialised to their order; the
        // operations and their order are the general code's.
        for n in [6usize, 12] {
            let a: Vec<f64> = (0..n * n)
                .map(|k| {
                    ((k * 7919 % 113) as f64 - 56.0) / 17.0
                        + if k % (n + 1) == 0 { 3.0 } else { 0.0 }
                })
                .collect();
            let lu = SmallLu::new(n, a.clone());
            let mut general = a.clone();
            let mut piv = vec![0; n];
            let (mn, mx, _) = eliminate(std::hint::black_box(n), &mut general, &mut piv);
            assert_eq!(lu.a, general);
            assert_eq!(lu.piv, piv);
            assert_eq!(lu.pivots, (mn, mx));
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let (mut x1, mut x2) = (b.clone(), b.clone());
            lu.solve(&mut x1);
            substitute(std::hint::black_box(n), &lu.a, &lu.piv, &mut x2);
            assert_eq!(x1, x2);
            let r: f64 = (0..n)
                .map(|i| ((0..n).map(|j| a[i * n + j] * x1[j]).sum::<f64>() - b[i]).abs())
                .fold(0.0, f64::max);
            assert!(r < 1e-12, "{r}");
        }
    }

    #[test]
    fn a_singular_matrix_is_flagged() {
        // Rank 1.
        let a = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, -1.0, -2.0, -3.0];
        assert!(SmallLu::new(3, a).is_singular(1e-12));
        assert!(SmallLu::new(2, vec![f64::NAN, 1.0, 1.0, 0.0]).is_singular(1e-12));
        assert!(SmallLu::new(2, vec![1.0, f64::NAN, 0.0, 1.0]).is_singular(1e-12));
        assert!(!SmallLu::new(2, vec![0.0, 1.0, 1.0, 0.0]).is_singular(1e-12));
    }
}
