//! The per-model loops of a unit, and the choice of the widest build the CPU has.

use stopgo_model::{
    AccParams, CaccMultiParams, CaccParams, FvdmParams, IdmParams, LinearCavParams,
    LinearHdvParams, OvmParams,
};

use super::layout::{Layout, Models, Segment, Stage, UnitOut};
use super::units::Unit;

impl Layout {
    /// Evaluates every piece of a unit, in order.
    ///
    /// On x86-64 the same code is also compiled for AVX2 and for AVX-512 and the widest the
    /// CPU has is chosen at run time: wider vectors for the cubics and the model (more drivers
    /// per instruction than the baseline's SSE2). FMA is not enabled (and
    /// Rust never fuses on its own), so every operation rounds as in the baseline build and all
    /// three give the same bits (the test `wide_and_baseline_builds_agree_bit_for_bit`).
    pub(super) fn eval_unit(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
        wide: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if wide {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, just checked.
                unsafe { self.eval_unit_avx512(segments, unit, s, out) };
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, just checked.
                unsafe { self.eval_unit_avx2(segments, unit, s, out) };
                return;
            }
        }
        let _ = wide;
        self.eval_unit_body(segments, unit, s, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) fn eval_unit_avx2(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        self.eval_unit_body(segments, unit, s, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    pub(super) fn eval_unit_avx512(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        self.eval_unit_body(segments, unit, s, out);
    }

    #[inline(always)]
    pub(super) fn eval_unit_body(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        let ov = self.ov;
        for piece in &unit.pieces {
            let v = piece.vehicles.clone();
            if s.same_time && s.past.all_settled(piece.lags.clone()) {
                self.reuse_piece(v, s.y, out);
                continue;
            }
            let seg = &segments[piece.segment];
            let local = v.start - seg.start..v.end - seg.start;
            let sc = &mut unit.scratch;
            match &seg.models {
                Models::Ovm(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &OvmParams, o| {
                        p.accel_mps2(&ov, o)
                    })
                }
                Models::Fvdm(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &FvdmParams, o| {
                        p.accel_mps2(&ov, o)
                    })
                }
                // All δ = 4: the vectorised loop, without the test of δ.
                Models::Idm(ps) if piece.idm_delta4 && s.flat => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &IdmParams, o| {
                        p.accel_mps2_delta4(o)
                    })
                }
                // Vehicle by vehicle: in a vectorised loop the compiler computes the `powf` of
                // δ ≠ 4 for every driver, also where δ = 4 skips it, and `powf` dominates.
                Models::Idm(ps) => self.eval_piece_in_order::<_, false, false>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &IdmParams, o, _| p.accel_mps2(o),
                    one,
                ),
                Models::LinearHdv(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &LinearHdvParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::LinearCav(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &LinearCavParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::Acc(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &AccParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::Cacc(ps) => self.eval_piece_in_order::<_, true, false>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &CaccParams, o, _| p.accel_mps2(o),
                    one,
                ),
                Models::CaccMulti(ps) => self.eval_piece_in_order::<_, true, true>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &CaccMultiParams, o, far| p.accel_mps2(o, far),
                    |p: &CaccMultiParams| p.predecessors as usize,
                ),
            }
        }
    }
}

/// Predecessor count of single-predecessor models.
pub(super) fn one<P>(_: &P) -> usize {
    1
}
