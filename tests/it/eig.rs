//! Eigenvalues of small real matrices: structured matrices that stall an unbounded
//! iteration, a far-from-normal closed loop against reference values, non-finite input.

use bauv::eig::{eigenvalues, eigenvalues_of, hessenberg_qr};
use nalgebra::{Complex, DMatrix};

#[test]
fn companion_matrix_that_stalls_the_unbounded_iteration() {
    // Observable canonical form of (z − 1)(z − 0.5)(z − 0.2).
    let m = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.1, 1.0, 0.0, -0.8, 0.0, 1.0, 1.7]);
    let e = eigenvalues(&m).unwrap();
    for (got, want) in e.iter().zip([1.0, 0.5, 0.2]) {
        assert!((got - Complex::new(want, 0.0)).norm() < 1e-12, "{e:?}");
    }
}

#[test]
fn rotation_and_jordan_block() {
    let m = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
    let e = eigenvalues(&m).unwrap();
    assert!(
        e.iter()
            .all(|z| (z.norm() - 1.0).abs() < 1e-14 && z.re.abs() < 1e-14)
    );
    let j = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
    assert!(
        eigenvalues(&j)
            .unwrap()
            .iter()
            .all(|z| (z - 1.0).norm() < 1e-5)
    );
    assert!(eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
}

#[test]
fn hessenberg_qr_on_small_matrices() {
    // A closed loop A_a − B_a K of the sweep (2 Hz, n_s = 5), far from normal; reference
    // eigenvalues (rounded to double) from a 50-digit computation.
    let a = [
        [
            -23.455337311437116,
            15.660138334182275,
            0.14948377336156776,
            -0.03545862414199003,
        ],
        [
            -32.44623372139256,
            21.63835966129094,
            0.16251862680905052,
            -0.0385505849531629,
        ],
        [
            -63.22130961654361,
            42.903952138283756,
            1.3392419850200736,
            -0.08047063416651799,
        ],
        [0.0, 0.0, -1.0, 1.0],
    ];
    let m = nalgebra::Matrix4::from_fn(|i, j| a[i][j]);
    let e = eigenvalues_of(&m).unwrap();
    let want = [
        0.344_008_116_210_498_35,
        0.163_240_064_706_770_9,
        0.014_987_299_553_334_976,
        0.000_028_854_403_294_642_167,
    ];
    for (got, want) in e.iter().zip(want) {
        assert!(got.im == 0.0 && (got.re - want).abs() < 1e-9, "{e:?}");
    }
    // A rotation-like pair and a real root: exact conjugates, positive part first.
    let r = hessenberg_qr([[0.5, -0.8, 0.0], [0.8, 0.5, 0.0], [0.0, 0.3, -0.25]]).unwrap();
    let pair: Vec<_> = r.iter().filter(|z| z.im != 0.0).collect();
    assert_eq!(pair.len(), 2);
    assert!(pair[0].im > 0.0 && *pair[1] == pair[0].conj());
    assert!((pair[0] - Complex::new(0.5, 0.8)).norm() < 1e-14);
    assert!(
        r.iter()
            .any(|z| (z - Complex::new(-0.25, 0.0)).norm() < 1e-14)
    );
    // The companion matrix that stalls the unbounded iteration, and non-finite input.
    let c = hessenberg_qr([[0.0, 0.0, 0.1], [1.0, 0.0, -0.8], [0.0, 1.0, 1.7]]).unwrap();
    for want in [1.0, 0.5, 0.2] {
        assert!(
            c.iter()
                .any(|z| (z - Complex::new(want, 0.0)).norm() < 1e-12)
        );
    }
    assert!(hessenberg_qr([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
    assert_eq!(hessenberg_qr([[2.0]]).unwrap(), [Complex::new(2.0, 0.0)]);
}
