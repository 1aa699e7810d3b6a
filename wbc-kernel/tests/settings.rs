//! The settings structs: per-type defaults chosen through `Real`.

use wbc_kernel::qp::Settings;
use wbc_kernel::report::WbcSettings;
use wbc_kernel::Real;

/// `Real::pick` returns its first argument for `f64` and its second (rounded) for `f32`, and
/// the defaults of both settings structs follow it (one field per struct checked against the
/// documented values of each column).
#[test]
fn defaults_are_picked_per_type() {
    assert!(!f64::SINGLE && f32::SINGLE);
    assert_eq!(f64::pick(1.0, 2.0), 1.0);
    assert_eq!(f32::pick(1.0, 2.0), 2.0f32);
    assert_eq!((f64::name(), f32::name()), ("f64", "f32"));
    assert_eq!(Settings::<f64>::default().primal_tol, 1e-9);
    assert_eq!(Settings::<f32>::default().primal_tol, 1e-5f32);
    assert_eq!(WbcSettings::<f64>::default().rank_tol, 1e-9);
    assert_eq!(WbcSettings::<f32>::default().rank_tol, 1e-5f32);
}
