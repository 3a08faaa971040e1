//! Unit tests of the parent module.
use super::*;

#[test]
fn interpolates_and_validates() {
    let p = SupportPolygon::centered(0.2, 0.1).unwrap();
    let r: ZmpReference<4> =
        ZmpReference::new(&[[0.0, -0.05, 0.0], [0.2, 0.05, 0.02]], &p).unwrap();
    assert_eq!(r.eval(0.1), [0.0, 0.01]);
    assert_eq!(r.eval(1.0), [0.05, 0.02]);
    assert!(matches!(
        ZmpReference::<4>::new(&[[0.0, 0.11, 0.0]], &p),
        Err(ZmpReferenceError::OutsidePolygon { knot: 0, .. })
    ));
    assert!(matches!(
        ZmpReference::<4>::new(&[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], &p),
        Err(ZmpReferenceError::TimesNotIncreasing { knot: 1, .. })
    ));
    assert!(matches!(
        ZmpReference::<1>::new(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], &p),
        Err(ZmpReferenceError::Full { .. })
    ));
    assert_eq!(
        ZmpReference::<1>::new(&[], &p),
        Err(ZmpReferenceError::Empty)
    );
    assert!(matches!(
        ZmpReference::<2>::new(&[[0.0, f64::NAN, 0.0]], &p),
        Err(ZmpReferenceError::NonFinite {
            field: "x",
            knot: Some(0)
        })
    ));
    assert_eq!(
        SupportPolygon::centered(-0.1, 0.1),
        Err(ZmpReferenceError::EmptyPolygon)
    );
    assert_eq!(p.clamp([0.3, -0.3]), [0.1, -0.05]);
}
