//! The loop each piece of a unit goes through, chosen by its drivers' model (the vectorised
//! one where the model has a kernel for it, else vehicle by vehicle), and the widest build of
//! the unit's loops the CPU has.

use stopgo_model::{CarFollowing, RunVisitor};

use super::gather::Scratch;
use super::layout::{Layout, Piece, Segment, Stage, UnitOut};
use super::units::Unit;

/// Whether a piece goes through the vectorised loop ([`CarFollowing::vectorises`]).
pub(super) struct Vectorises;

impl RunVisitor for Vectorises {
    type Output = bool;

    fn visit<M: CarFollowing>(self, run: &[M]) -> bool {
        M::vectorises(run)
    }
}

/// One evaluation of a piece: its drivers' model chooses the loop.
pub(super) struct EvalPiece<'a, 'o> {
    pub(super) layout: &'a Layout,
    pub(super) piece: &'a Piece,
    pub(super) s: Stage<'a>,
    pub(super) scratch: &'a mut Scratch,
    pub(super) out: &'a mut UnitOut<'o>,
}

impl RunVisitor for EvalPiece<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn visit<M: CarFollowing>(self, ps: &[M]) {
        let EvalPiece {
            layout,
            piece,
            s,
            scratch,
            out,
        } = self;
        let ov = layout.ov;
        if piece.vectorised && s.flat && !piece.views {
            layout.eval_piece(ps, piece, s, scratch, out, |p: &M, o| {
                p.accel_mps2_vectorised(&ov, o)
            })
        } else if piece.vectorised && s.flat {
            // Vehicle by vehicle to read the earlier views, with the vectorised loop's law
            // (the same bits as it would give).
            layout.eval_piece_in_order(
                ps,
                piece.vehicles.clone(),
                piece.bounded,
                true,
                s,
                out,
                |p: &M, o| p.accel_mps2_vectorised(&ov, o),
            )
        } else {
            layout.eval_piece_in_order(
                ps,
                piece.vehicles.clone(),
                piece.bounded,
                piece.views,
                s,
                out,
                |p: &M, o| p.accel_mps2(&ov, o),
            )
        }
    }
}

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
        for piece in &unit.pieces {
            let v = piece.vehicles.clone();
            if s.same_time && s.past.all_settled(piece.lags.clone()) {
                self.reuse_piece(v, &s, out);
                continue;
            }
            let seg = &segments[piece.segment];
            let eval = EvalPiece {
                layout: self,
                piece,
                s,
                scratch: &mut unit.scratch,
                out: &mut *out,
            };
            seg.models
                .visit(v.start - seg.start..v.end - seg.start, eval);
        }
    }
}
