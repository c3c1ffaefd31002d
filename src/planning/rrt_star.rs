//! (being written)
use super::budget::Budget;
use super::problem::{Problem, RawPlan};
pub fn plan<R: rand::Rng>(_p: &Problem, _b: &Budget, _r: &mut R) -> RawPlan {
    RawPlan::failed("not implemented", 0)
}
