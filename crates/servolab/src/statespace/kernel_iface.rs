//! The controller interface of the closed-loop kernel, defined here until the shared kernel
//! lands (it will then replace this definition; the signature is the kernel's).

/// A discrete controller the closed-loop kernel can run, generic over the lane type `L`.
pub trait LoopController<L> {
    /// The controller's memory between samples.
    type State;
    /// The state at rest, before sample 0.
    fn start(&self) -> Self::State;
    /// v(k) (unclipped) from sample index k, r(k), y(k) and the applied (clipped) u(k-1).
    fn command(&self, state: &mut Self::State, k: usize, r: L, y: L, applied_prev: L) -> L;
}
