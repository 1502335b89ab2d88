//! A trajectory whose lane order changes (cut-ins and cut-outs, docs/format.md §7): the file has a
//! `predecessor` column naming the vehicle each row's vehicle follows.
//!
//! The platoon is then every vehicle the file ever holds, each in a slot of its own (ids in
//! order, as without the column), and a step may lack some of them: a vehicle not in the
//! file at a step has NaN position, speed, spacing and gap there and follows nobody. So the
//! accumulators see one fixed set of vehicles, exactly as the runner's summary does (its
//! frames carry every id of the run, NaN while a vehicle is not in the lane), and a
//! vehicle's amplitude is undefined when its DFT window holds a step without it.
//!
//! The accumulators are sized at the first step, so the vehicles are known before it: the
//! file is read once for them ([`TrajectoryReader::lane_vehicles`]) and then again with
//! them ([`TrajectoryReader::seed_lane`]); a reader left unseeded finds them as it goes,
//! which only that first reading needs.

use std::io::Read;

use super::{natural_cmp, IdTable, Row, TrajectoryReader, TrajectoryStep};
use crate::trajectory_error::TrajectoryError;

/// Every vehicle of a file with a `predecessor` column, in platoon order, with the numbers
/// its ids were given: what a second reading of the same file starts from.
#[derive(Debug, Clone)]
pub struct LaneVehicles {
    id_table: IdTable,
    ids: Vec<u64>,
}

impl LaneVehicles {
    /// The vehicles' ids, in platoon order.
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }
}

impl<R: Read> TrajectoryReader<R> {
    /// Whether the file has a `predecessor` column (docs/format.md §7): its lane order may change,
    /// and each row names the vehicle it follows.
    pub fn has_predecessor_column(&self) -> bool {
        self.columns.has(super::Role::Predecessor)
    }

    /// Reads the whole file for the vehicles it holds; `None` without a `predecessor`
    /// column (the first step's vehicles are the platoon then).
    pub fn lane_vehicles(mut self) -> Result<Option<LaneVehicles>, TrajectoryError> {
        if !self.has_predecessor_column() {
            return Ok(None);
        }
        while self.next_step()?.is_some() {}
        Ok(Some(LaneVehicles {
            id_table: self.id_table,
            ids: self.ids,
        }))
    }

    /// Takes the vehicles of an earlier reading of the same file before the first step, so
    /// that every step has a slot for each of them. A row of a vehicle not among them is
    /// refused ([`TrajectoryError::UnexpectedVehicle`]).
    pub fn seed_lane(&mut self, lane: LaneVehicles) {
        self.id_table = lane.id_table;
        for id in lane.ids {
            self.insert_slot(id);
        }
        self.seeded = true;
    }

    pub(super) fn next_lane_step(
        &mut self,
        first: Row,
    ) -> Result<TrajectoryStep<'_>, TrajectoryError> {
        let t_s = first.t_s;
        let stamp = self.steps + 1;
        let mut last_line = first.line;
        self.x_m.fill(f64::NAN);
        self.speed_mps.fill(f64::NAN);
        self.spacing_cell_m.fill(f64::NAN);
        self.gap_cell_m.fill(f64::NAN);
        self.predecessor_cell.fill(None);
        self.place_in_lane(&first, stamp)?;
        loop {
            match self.read_row()? {
                None => {
                    self.finished = true;
                    break;
                }
                Some(row) if row.t_s == t_s => {
                    last_line = row.line;
                    self.place_in_lane(&row, stamp)?;
                }
                Some(row) => {
                    self.check_next_time(&row, t_s)?;
                    self.pending = Some(row);
                    break;
                }
            }
        }
        self.link_lane(t_s)?;
        self.steps += 1;
        Ok(self.step(t_s, first.line, last_line))
    }

    /// The slot of vehicle `id`, if it has one.
    fn lane_slot(&self, id: u64) -> Option<usize> {
        if self.id_table.uses_names() {
            usize::try_from(id)
                .ok()
                .and_then(|k| self.slot_of_name.get(k).copied())
                .filter(|&slot| slot != usize::MAX)
        } else {
            self.ids.binary_search(&id).ok()
        }
    }

    /// Gives vehicle `id` a slot in platoon order (ids ascending, names in natural order).
    fn insert_slot(&mut self, id: u64) -> usize {
        let at = if self.id_table.uses_names() {
            let table = &self.id_table;
            self.ids
                .partition_point(|&other| natural_cmp(table.text(other), table.text(id)).is_lt())
        } else {
            self.ids.partition_point(|&other| other < id)
        };
        self.ids.insert(at, id);
        for values in [
            &mut self.x_m,
            &mut self.speed_mps,
            &mut self.length_m,
            &mut self.spacing_cell_m,
            &mut self.gap_cell_m,
            &mut self.spacing_m,
            &mut self.gap_m,
        ] {
            values.insert(at, f64::NAN);
        }
        self.seen.insert(at, 0);
        self.predecessor_cell.insert(at, None);
        self.predecessor.insert(at, None);
        if self.id_table.uses_names() {
            // Slots after `at` moved: number them again.
            self.slot_of_name = vec![usize::MAX; self.id_table.texts.len()];
            for (slot, &vehicle) in self.ids.iter().enumerate() {
                if let Some(s) = usize::try_from(vehicle)
                    .ok()
                    .and_then(|k| self.slot_of_name.get_mut(k))
                {
                    *s = slot;
                }
            }
        }
        at
    }

    fn place_in_lane(&mut self, row: &Row, stamp: u64) -> Result<(), TrajectoryError> {
        let i = match self.lane_slot(row.vehicle) {
            Some(i) => i,
            None if !self.seeded => self.insert_slot(row.vehicle),
            None => {
                return Err(TrajectoryError::UnexpectedVehicle {
                    line: row.line,
                    vehicle: self.shown(row.vehicle),
                    t_s: row.t_s,
                })
            }
        };
        self.fill_slot(i, row, stamp)?;
        self.predecessor_cell[i] = row.predecessor.map(|p| (p, row.line));
        Ok(())
    }

    /// Resolves each row's predecessor to a slot of this step, and the spacings and gaps
    /// the cells leave empty: `x_p − x_i` and `spacing − length_p` for predecessor `p`.
    fn link_lane(&mut self, t_s: f64) -> Result<(), TrajectoryError> {
        for i in 0..self.ids.len() {
            let p = match self.predecessor_cell[i] {
                None => None,
                Some((id, line)) => {
                    // In the file at this step (seen with the same stamp), and not itself.
                    let slot = self
                        .lane_slot(id)
                        .filter(|&p| p != i && self.seen[p] == self.seen[i]);
                    match slot {
                        Some(p) => Some(p),
                        None => {
                            return Err(TrajectoryError::AbsentPredecessor {
                                line,
                                vehicle: self.shown(self.ids[i]),
                                predecessor: self.shown(id),
                                t_s,
                            })
                        }
                    }
                }
            };
            self.predecessor[i] = p;
            let spacing_m = match (self.spacing_cell_m[i], p) {
                (cell, _) if !cell.is_nan() => cell,
                (_, Some(p)) => self.x_m[p] - self.x_m[i],
                (_, None) => f64::NAN,
            };
            self.spacing_m[i] = spacing_m;
            self.gap_m[i] = match (self.gap_cell_m[i], p) {
                (cell, _) if !cell.is_nan() => cell,
                (_, Some(p)) => spacing_m - self.length_m[p],
                (_, None) => f64::NAN,
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;

    use super::*;

    /// Per step: ids, positions, speeds, spacings, gaps, predecessors (as slots).
    type LaneStep = (
        Vec<u64>,
        Vec<f64>,
        Vec<f64>,
        Vec<f64>,
        Vec<f64>,
        Vec<Option<usize>>,
    );

    fn steps(reader: &mut TrajectoryReader<Cursor<&[u8]>>) -> Vec<LaneStep> {
        let mut out = Vec::new();
        while let Some(s) = reader.next_step().expect("step") {
            out.push((
                s.vehicle_ids.to_vec(),
                s.position_m.to_vec(),
                s.sample.speed_mps.to_vec(),
                s.sample.spacing_m.to_vec(),
                s.sample.gap_m.to_vec(),
                s.predecessor.to_vec(),
            ));
        }
        out
    }

    const NAMED: &str = "t,vehicle,x,v,length,predecessor\n\
        0,a0,100,20,4,\n0,a1,80,20,4,a0\n\
        0.5,a0,110,20,4,\n0.5,a2,95,18,3,a0\n0.5,a1,90,20,4,a2\n\
        1,a0,120,20,4,\n1,a1,100,20,4,a0\n";

    fn same(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    }

    #[test]
    fn spacings_follow_the_named_predecessor_and_absent_vehicles_are_nan() {
        let first = TrajectoryReader::new(Cursor::new(NAMED.as_bytes())).expect("header");
        assert!(first.has_predecessor_column());
        let lane = first.lane_vehicles().expect("read").expect("lane");
        assert_eq!(lane.ids(), &[0, 1, 2]);
        let mut reader = TrajectoryReader::new(Cursor::new(NAMED.as_bytes())).expect("header");
        reader.seed_lane(lane);
        let s = steps(&mut reader);
        let nan = f64::NAN;
        // t = 0: a2 not there yet.
        assert!(same(&s[0].1, &[100.0, 80.0, nan]));
        assert!(same(&s[0].3, &[nan, 20.0, nan]));
        assert!(same(&s[0].4, &[nan, 16.0, nan]));
        assert_eq!(s[0].5, vec![None, Some(0), None]);
        // t = 0.5: a2 between a0 and a1; a1's gap to a2 uses a2's own length.
        assert!(same(&s[1].3, &[nan, 5.0, 15.0]));
        assert!(same(&s[1].4, &[nan, 2.0, 11.0]));
        assert_eq!(s[1].5, vec![None, Some(2), Some(0)]);
        // t = 1: a2 gone.
        assert!(same(&s[2].2, &[20.0, 20.0, nan]));
        assert!(same(&s[2].3, &[nan, 20.0, nan]));
        assert_eq!(s[2].5, vec![None, Some(0), None]);
    }

    #[test]
    fn a_new_id_takes_its_place_in_id_order_and_a_seeded_reader_refuses_strangers() {
        let text = "t,vehicle,x,v,predecessor\n0,0,100,20,\n0,2,80,20,0\n\
            1,0,120,20,\n1,1,110,19,0\n1,2,100,20,1\n";
        let mut reader = TrajectoryReader::new(Cursor::new(text.as_bytes())).expect("header");
        let s = steps(&mut reader);
        assert_eq!(s[0].0, vec![0, 2]);
        assert_eq!(s[1].0, vec![0, 1, 2]);
        assert!(same(&s[1].1, &[120.0, 110.0, 100.0]));
        assert!(same(&s[1].3[1..], &[10.0, 10.0]));
        assert_eq!(s[1].5, vec![None, Some(0), Some(1)]);

        let mut seeded = TrajectoryReader::new(Cursor::new(text.as_bytes())).expect("header");
        seeded.seed_lane(LaneVehicles {
            id_table: IdTable::default(),
            ids: vec![0, 2],
        });
        assert!(seeded.next_step().is_ok());
        assert!(matches!(
            seeded.next_step(),
            Err(TrajectoryError::UnexpectedVehicle { line: 5, .. })
        ));
    }

    #[test]
    fn a_vehicle_following_itself_or_an_absent_one_is_refused_with_its_line() {
        for text in [
            "t,vehicle,x,v,predecessor\n0,0,100,20,\n0,1,80,20,1\n",
            "t,vehicle,x,v,predecessor\n0,0,100,20,\n0,1,80,20,4\n",
        ] {
            let mut reader = TrajectoryReader::new(Cursor::new(text.as_bytes())).expect("header");
            assert!(matches!(
                reader.next_step(),
                Err(TrajectoryError::AbsentPredecessor { line: 3, .. })
            ));
        }
    }
}
