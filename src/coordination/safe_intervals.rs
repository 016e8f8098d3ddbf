//! Safe intervals: when a robot may stand at a point or start along an edge without coming too
//! close to robots whose motions are already reserved.
//!
//! Two discs conflict when their centres are closer than the sum of their radii plus a margin.
//! Standing still next to a piecewise-linear motion gives a quadratic per piece, solved in closed
//! form. Moving along an edge gives, per reserved piece, a convex set of (time, departure time)
//! pairs within reach, so the departures that conflict form one interval, whose ends are found in
//! closed form from the roots of quadratics on the boundary of the common time window.
//!
//! [`ReservationIndex`] buckets the reserved pieces in a grid so that a query only looks at the
//! pieces that can come within reach of it.

use rustc_hash::{FxHashMap, FxHashSet};

use nalgebra::Vector2;

use super::motion::{linear_closest_approach, Motion};
use crate::geometry::{distance, Point};

/// Extra reach added in planning so that float rounding cannot turn a plan into a touching
/// conflict, metres.
pub const PLANNING_SLACK: f64 = 1e-7;
/// Widening of computed unsafe departure intervals, seconds: a search's bisection tolerance on
/// both sides; in closed form only the end is widened, so a robot planned to leave right after
/// another's conflicting departures keeps this much time clear of them. Widening the start too
/// would leave a robot planned between two others that were planned against it (a convoy) a
/// window of zero width around its own departure, which rounding closes: re-booking its own
/// feasible route would then be refused. The start needs no widening for safety, as every
/// reach holds [`PLANNING_SLACK`] beyond the separation.
const DEPARTURE_SLACK: f64 = 1e-6;

/// A reserved motion of another robot of radius `radius` metres. Before its first point the
/// robot stands at its start; after its last it stands at its last point until `until`.
#[derive(Debug, Clone)]
pub struct MovingDisc {
    pub motion: Motion,
    pub radius: f64,
    /// The reservation ends here, seconds: from then on the disc is gone. `f64::INFINITY` for a
    /// robot that stays for ever (a fleet plan's robots at their goals).
    pub until: f64,
}

impl MovingDisc {
    /// A disc that stays at the end of its motion for ever.
    pub fn for_ever(motion: Motion, radius: f64) -> Self {
        Self {
            motion,
            radius,
            until: f64::INFINITY,
        }
    }
}

/// A closed time interval in seconds; `end` may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub start: f64,
    pub end: f64,
}

impl Interval {
    /// The part from t = 0 on of the same interval `by` seconds later (infinite ends stay
    /// infinite); `None` when it ends before 0.
    fn shifted(self, by: f64) -> Option<Self> {
        let end = self.end + by;
        (end >= 0.0).then(|| Self {
            start: (self.start + by).max(0.0),
            end,
        })
    }
}

/// One linear piece of a reserved motion: from `from` at `t0` to `to` at `t1` (t0 may be −∞ and
/// t1 +∞ for the parked pieces before departure and after arrival, with `from == to`).
#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    t1: f64,
    from: Point,
    to: Point,
}

impl Piece {
    fn position(&self, t: f64) -> Point {
        if self.from == self.to || !self.t0.is_finite() || !self.t1.is_finite() || self.t1 <= self.t0 {
            return self.from;
        }
        let fraction = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0);
        self.from + (self.to - self.from) * fraction
    }

    /// Distance of the piece's path from the segment [a, b] is at least this lower bound.
    fn far_from(&self, a: Point, b: Point, reach: f64) -> bool {
        let (min_x, max_x) = (
            self.from.x.min(self.to.x) - reach,
            self.from.x.max(self.to.x) + reach,
        );
        let (min_y, max_y) = (
            self.from.y.min(self.to.y) - reach,
            self.from.y.max(self.to.y) + reach,
        );
        a.x.max(b.x) < min_x || a.x.min(b.x) > max_x || a.y.max(b.y) < min_y || a.y.min(b.y) > max_y
    }
}

/// The disc's motion as linear pieces, cut at its end (`until`).
fn pieces(disc: &MovingDisc) -> Vec<Piece> {
    let mut pieces = uncut_pieces(&disc.motion);
    if disc.until.is_finite() {
        pieces.retain(|piece| piece.t0 < disc.until);
        if let Some(last) = pieces.last_mut().filter(|last| last.t1 > disc.until) {
            last.to = last.position(disc.until);
            last.t1 = disc.until;
        }
    }
    pieces
}

fn uncut_pieces(motion: &Motion) -> Vec<Piece> {
    let points = motion.points();
    let first = points[0];
    let last = points[points.len() - 1];
    let mut pieces = vec![Piece {
        t0: f64::NEG_INFINITY,
        t1: first.t,
        from: first.point,
        to: first.point,
    }];
    pieces.extend(
        points
            .windows(2)
            .filter(|pair| pair[1].t > pair[0].t)
            .map(|pair| Piece {
                t0: pair[0].t,
                t1: pair[1].t,
                from: pair[0].point,
                to: pair[1].point,
            }),
    );
    pieces.push(Piece {
        t0: last.t,
        t1: f64::INFINITY,
        from: last.point,
        to: last.point,
    });
    pieces
}

/// Sorts and merges overlapping intervals.
pub fn merge(mut intervals: Vec<Interval>) -> Vec<Interval> {
    // Unstable is enough: intervals with equal starts merge into one whatever their order.
    intervals.sort_unstable_by(|a, b| a.start.total_cmp(&b.start));
    let mut kept: usize = 0;
    for read in 0..intervals.len() {
        let interval = intervals[read];
        match kept.checked_sub(1).map(|last| &mut intervals[last]) {
            Some(last) if interval.start <= last.end => last.end = last.end.max(interval.end),
            _ => {
                intervals[kept] = interval;
                kept += 1;
            }
        }
    }
    intervals.truncate(kept);
    intervals
}

/// The complement of merged `unsafe_times` within [0, ∞).
pub fn complement(unsafe_times: &[Interval]) -> Vec<Interval> {
    let mut safe = Vec::new();
    let mut cursor = 0.0;
    for interval in unsafe_times {
        if interval.start > cursor {
            safe.push(Interval {
                start: cursor,
                end: interval.start,
            });
        }
        cursor = f64::max(cursor, interval.end);
    }
    if cursor.is_finite() {
        safe.push(Interval {
            start: cursor,
            end: f64::INFINITY,
        });
    }
    safe
}

/// Times (≥ 0) at which a disc of radius `radius` standing at `point` would conflict with a
/// reserved disc, merged. Scans every reserved piece; [`ReservationIndex::unsafe_times_at`]
/// gives the same intervals faster.
pub fn unsafe_times_at(point: Point, radius: f64, reserved: &[MovingDisc], margin: f64) -> Vec<Interval> {
    let mut intervals = Vec::new();
    for disc in reserved {
        let reach = radius + disc.radius + margin + PLANNING_SLACK;
        for piece in pieces(disc) {
            push_standing_conflict(&piece, point, reach, &mut intervals);
        }
    }
    merge(intervals)
}

/// Appends to `intervals` the times (≥ 0) at which `piece` comes closer than `reach` to `point`.
fn push_standing_conflict(piece: &Piece, point: Point, reach: f64, intervals: &mut Vec<Interval>) {
    if piece.far_from(point, point, reach) {
        return;
    }
    if let Some((start, end)) = standing_conflict(piece, point, reach) {
        if end >= 0.0 {
            intervals.push(Interval {
                start: start.max(0.0),
                end,
            });
        }
    }
}

/// Safe intervals of a point: the complement of [`unsafe_times_at`].
#[cfg(test)]
pub fn safe_intervals_at(point: Point, radius: f64, reserved: &[MovingDisc], margin: f64) -> Vec<Interval> {
    complement(&unsafe_times_at(point, radius, reserved, margin))
}

/// Open time interval during which the piece comes closer than `reach` to the fixed `point`.
fn standing_conflict(piece: &Piece, point: Point, reach: f64) -> Option<(f64, f64)> {
    let moving = piece.from != piece.to && piece.t0.is_finite() && piece.t1.is_finite();
    if !moving {
        return (distance(piece.from, point) < reach).then_some((piece.t0, piece.t1));
    }
    let velocity = (piece.to - piece.from) / (piece.t1 - piece.t0);
    let offset = piece.from - point;
    let a = velocity.norm_squared();
    let b = offset.dot(&velocity);
    let c = offset.norm_squared() - reach * reach;
    let discriminant = b * b - a * c;
    if discriminant <= 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let start = piece.t0 + (-b - root) / a;
    let end = piece.t0 + (-b + root) / a;
    let start = start.max(piece.t0);
    let end = end.min(piece.t1);
    (start < end).then_some((start, end))
}

/// Departure times (≥ 0) at which moving from `from` to `to` in `duration` seconds would conflict
/// with a reserved disc, merged and slightly widened. Scans every reserved piece;
/// [`ReservationIndex::unsafe_departures`] gives the same intervals faster.
pub fn unsafe_departures(
    from: Point,
    to: Point,
    duration: f64,
    radius: f64,
    reserved: &[MovingDisc],
    margin: f64,
) -> Vec<Interval> {
    let mut intervals = Vec::new();
    for disc in reserved {
        let reach = radius + disc.radius + margin + PLANNING_SLACK;
        for piece in pieces(disc) {
            if !piece.far_from(from, to, reach) && segment_distance(from, to, piece.from, piece.to) < reach {
                intervals.extend(departure_conflict(&piece, from, to, duration, reach));
            }
        }
    }
    merge(intervals)
}

/// Distance between the segments [a, b] and [c, d], metres (0 when they cross). A traveller on
/// [a, b] and a piece on [c, d] never come closer than this, at any times.
pub fn segment_distance(a: Point, b: Point, c: Point, d: Point) -> f64 {
    let cross = |o: Point, p: Point, q: Point| (p - o).perp(&(q - o));
    let (abc, abd, cda, cdb) = (cross(a, b, c), cross(a, b, d), cross(c, d, a), cross(c, d, b));
    if abc * abd < 0.0 && cda * cdb < 0.0 {
        return 0.0;
    }
    let to_segment = |p: Point, s: Point, e: Point| {
        let along = e - s;
        let squared = along.norm_squared();
        let fraction = if squared > 0.0 {
            ((p - s).dot(&along) / squared).clamp(0.0, 1.0)
        } else {
            0.0
        };
        distance(p, s + along * fraction)
    };
    to_segment(a, c, d)
        .min(to_segment(b, c, d))
        .min(to_segment(c, a, b))
        .min(to_segment(d, a, b))
}

/// The cell under which pieces too long for the grid are filed (no real cell: coordinates
/// would have to be about 10^19 cells away).
const OVERFLOW_CELL: (i64, i64) = (i64::MIN, i64::MIN);

/// One piece of a reserved motion with the radius of its disc (metres) and its path's bounding
/// box `min`–`max` (metres).
#[derive(Debug, Clone, Copy)]
struct ReservedPiece {
    piece: Piece,
    radius: f64,
    min: Point,
    max: Point,
    /// Cell of `min` (column, row), so that a query finds a piece's home cell without
    /// rounding coordinates again.
    min_cell: (i64, i64),
}

/// One piece filed under a cell, with its time span inline so that a query for another time
/// skips it without reading the piece.
#[derive(Debug, Clone, Copy)]
struct CellEntry {
    /// Start and end of the piece, seconds ([`Piece::t0`], [`Piece::t1`]).
    t0: f64,
    t1: f64,
    number: u32,
}

/// Reserved motions cut into linear pieces and bucketed by their paths' bounding boxes in a
/// sparse uniform grid, so that a point or edge query looks only at pieces whose box comes within
/// the largest possible reach of it. Motions are added one at a time ([`Self::push`]), so a
/// planner that reserves robot after robot keeps one index instead of rebuilding it per search.
/// The exact per-piece tests are those of [`unsafe_times_at`] and [`unsafe_departures`], which
/// also skip every piece whose box is farther than the reach along x or y; the grid only avoids
/// visiting those pieces, so the answers are identical.
#[derive(Debug, Clone)]
pub struct ReservationIndex {
    pieces: Vec<ReservedPiece>,
    /// Side of a square cell, metres; cell (i, j) covers [i·side, (i+1)·side) × [j·side, (j+1)·side).
    cell_size: f64,
    /// Pieces whose bounding box overlaps each non-empty cell.
    cells: FxHashMap<(i64, i64), Vec<CellEntry>>,
    /// Largest reserved radius, metres.
    largest_radius: f64,
    /// Another index answered as part of this one, its times shifted ([`Self::on_base`]).
    base: Option<ShiftedIndex>,
}

/// An index kept between searches whose times count from another origin: a time t of the
/// searches is t + `shift` seconds in `index` (a fleet manager keeps one index per map from
/// one origin and plans each request from its own "now").
#[derive(Debug, Clone)]
pub struct ShiftedIndex {
    pub index: std::sync::Arc<ReservationIndex>,
    /// Seconds from the index's origin to the searches' origin.
    pub shift: f64,
}

/// Most cells one piece is filed under; a piece whose box covers more is filed under the
/// overflow cell, which every query looks at (long pieces are rare on the roadmaps of floors).
const MAX_CELLS_PER_PIECE: i64 = 4096;

impl ReservationIndex {
    /// Indexes every piece of every reserved motion, with cells sized for them.
    #[cfg(test)]
    pub fn new(reserved: &[MovingDisc]) -> Self {
        let largest = reserved.iter().map(|disc| disc.radius).fold(0.0, f64::max);
        let mut index = Self::with_reach(2.0 * largest);
        for disc in reserved {
            index.push(disc);
        }
        index
    }

    /// An empty index whose cells suit queries that reach about `reach` metres (the sum of two
    /// radii and the margin): cells of four times that, at least 0.5 m.
    pub fn with_reach(reach: f64) -> Self {
        Self {
            pieces: Vec::new(),
            cell_size: (4.0 * reach).max(0.5),
            cells: FxHashMap::default(),
            largest_radius: 0.0,
            base: None,
        }
    }

    /// [`Self::with_reach`] that also answers for every motion of `base` (nothing of it is
    /// copied; motions pushed later go into this index only).
    pub fn on_base(reach: f64, base: ShiftedIndex) -> Self {
        Self {
            base: Some(base),
            ..Self::with_reach(reach)
        }
    }

    /// Takes the pieces `numbers` (as [`Self::push`] returned them) out of every answer: their
    /// time spans become empty and they leave the cells, so no query meets or steps over them
    /// (their records stay until the index is made again).
    pub fn retire(&mut self, numbers: std::ops::Range<u32>) {
        const GONE: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut cells = FxHashSet::default();
        for number in numbers.clone() {
            let Some(reserved) = self.pieces.get_mut(number as usize) else {
                continue;
            };
            (reserved.piece.t0, reserved.piece.t1) = GONE;
            let (min, max) = (reserved.min, reserved.max);
            let (columns, rows) = self.cell_range(min, max);
            for row in rows {
                for column in columns.clone() {
                    cells.insert((column, row));
                }
            }
        }
        for cell in cells {
            if let Some(entries) = self.cells.get_mut(&cell) {
                entries.retain(|entry| !numbers.contains(&entry.number));
                if entries.is_empty() {
                    self.cells.remove(&cell);
                }
            }
        }
    }

    /// Pieces filed so far (live or retired), the measure of when to make the index again.
    pub fn piece_count(&self) -> usize {
        self.pieces.len()
    }

    /// Adds every piece of `disc`'s motion; returns their numbers (for [`Self::retire`]).
    pub fn push(&mut self, disc: &MovingDisc) -> std::ops::Range<u32> {
        let first = self.pieces.len() as u32;
        self.largest_radius = self.largest_radius.max(disc.radius);
        for piece in pieces(disc) {
            let min = Point::new(piece.from.x.min(piece.to.x), piece.from.y.min(piece.to.y));
            let max = Point::new(piece.from.x.max(piece.to.x), piece.from.y.max(piece.to.y));
            let reserved = ReservedPiece {
                piece,
                radius: disc.radius,
                min,
                max,
                min_cell: (self.cell_of(min.x), self.cell_of(min.y)),
            };
            let number = self.pieces.len() as u32;
            let (columns, rows) = self.cell_range(reserved.min, reserved.max);
            for row in rows {
                for column in columns.clone() {
                    self.cells.entry((column, row)).or_default().push(CellEntry {
                        t0: piece.t0,
                        t1: piece.t1,
                        number,
                    });
                }
            }
            self.pieces.push(reserved);
        }
        first..self.pieces.len() as u32
    }

    /// Cell coordinate of `value` metres.
    fn cell_of(&self, value: f64) -> i64 {
        // Saturating float-to-int conversion: far-away and non-finite coordinates clamp.
        (value / self.cell_size).floor() as i64
    }

    /// Column and row ranges of the cells overlapping the box `min`–`max`, or the overflow cell
    /// alone for a box covering more than [`MAX_CELLS_PER_PIECE`] cells.
    fn cell_range(
        &self,
        min: Point,
        max: Point,
    ) -> (std::ops::RangeInclusive<i64>, std::ops::RangeInclusive<i64>) {
        let (x0, x1) = (self.cell_of(min.x), self.cell_of(max.x));
        let (y0, y1) = (self.cell_of(min.y), self.cell_of(max.y));
        let cells =
            (x1.saturating_sub(x0).saturating_add(1)).saturating_mul(y1.saturating_sub(y0).saturating_add(1));
        if !(1..=MAX_CELLS_PER_PIECE).contains(&cells) {
            return (
                OVERFLOW_CELL.0..=OVERFLOW_CELL.0,
                OVERFLOW_CELL.1..=OVERFLOW_CELL.1,
            );
        }
        (x0..=x1, y0..=y1)
    }

    /// Calls `visit` once for every piece whose bounding box overlaps the box of `a` and `b`
    /// grown by `grow` metres and whose time span meets `during` (seconds, ends included), and
    /// for every such piece filed under the overflow cell. A piece stored in several cells is
    /// reported only from the cell holding the lower-left corner of its overlap with the query
    /// box.
    fn for_each_near(
        &self,
        a: Point,
        b: Point,
        grow: f64,
        during: (f64, f64),
        mut visit: impl FnMut(&ReservedPiece),
    ) {
        if self.pieces.is_empty() {
            return;
        }
        let low = Point::new(a.x.min(b.x) - grow, a.y.min(b.y) - grow);
        let high = Point::new(a.x.max(b.x) + grow, a.y.max(b.y) + grow);
        let overlaps = |piece: &ReservedPiece| {
            piece.min.x.max(low.x) <= piece.max.x.min(high.x)
                && piece.min.y.max(low.y) <= piece.max.y.min(high.y)
        };
        let meets = |t0: f64, t1: f64| t1 >= during.0 && t0 <= during.1;
        if let Some(overflow) = self.cells.get(&OVERFLOW_CELL) {
            for entry in overflow {
                let piece = &self.pieces[entry.number as usize];
                if meets(entry.t0, entry.t1) && overlaps(piece) {
                    visit(piece);
                }
            }
        }
        let (columns, rows) = self.cell_range(low, high);
        let scan_cells = (columns.end() - columns.start() + 1).saturating_mul(rows.end() - rows.start() + 1);
        if scan_cells as usize > self.cells.len() || columns.start() == &OVERFLOW_CELL.0 {
            // A query box larger than the filled grid: visit the pieces directly.
            for piece in &self.pieces {
                if meets(piece.piece.t0, piece.piece.t1) && overlaps(piece) && !self.filed_in_overflow(piece)
                {
                    visit(piece);
                }
            }
            return;
        }
        let (first_column, first_row) = (*columns.start(), *rows.start());
        for row in rows {
            for column in columns.clone() {
                let Some(entries) = self.cells.get(&(column, row)) else {
                    continue;
                };
                for entry in entries {
                    if !meets(entry.t0, entry.t1) {
                        continue;
                    }
                    let piece = &self.pieces[entry.number as usize];
                    // The cell of the overlap's lower-left corner, max(piece.min, low) per axis:
                    // rounding down is monotone, so it is the larger of the two cells.
                    let home = piece.min_cell.0.max(first_column) == column
                        && piece.min_cell.1.max(first_row) == row;
                    if home && overlaps(piece) {
                        visit(piece);
                    }
                }
            }
        }
    }

    /// Is `piece` filed under the overflow cell (its box spans too many cells)?
    fn filed_in_overflow(&self, piece: &ReservedPiece) -> bool {
        self.cell_range(piece.min, piece.max).0.start() == &OVERFLOW_CELL.0
    }

    /// Same as [`unsafe_times_at`] against the indexed motions.
    pub fn unsafe_times_at(&self, point: Point, radius: f64, margin: f64) -> Vec<Interval> {
        self.unsafe_times_from(point, radius, margin, f64::NEG_INFINITY)
    }

    /// [`Self::unsafe_times_at`] as far as times from `earliest` seconds on go: intervals that end
    /// before `earliest` may be missing (pieces over by then are not looked at). A space-time
    /// search knows the earliest time a robot can reach a point and asks only from then.
    pub fn unsafe_times_from(&self, point: Point, radius: f64, margin: f64, earliest: f64) -> Vec<Interval> {
        let mut intervals = Vec::new();
        let grow = radius + self.largest_radius + margin + PLANNING_SLACK;
        self.for_each_near(point, point, grow, (earliest, f64::INFINITY), |reserved| {
            let reach = radius + reserved.radius + margin + PLANNING_SLACK;
            push_standing_conflict(&reserved.piece, point, reach, &mut intervals);
        });
        if let Some(base) = &self.base {
            let shifted = base
                .index
                .unsafe_times_from(point, radius, margin, earliest + base.shift);
            intervals.extend(
                shifted
                    .into_iter()
                    .filter_map(|interval| interval.shifted(-base.shift)),
            );
        }
        merge(intervals)
    }

    /// Same as [`unsafe_departures`] against the indexed motions.
    #[cfg(test)]
    pub fn unsafe_departures(
        &self,
        from: Point,
        to: Point,
        duration: f64,
        radius: f64,
        margin: f64,
    ) -> Vec<Interval> {
        self.unsafe_departures_within(
            from,
            to,
            duration,
            radius,
            margin,
            f64::NEG_INFINITY,
            f64::INFINITY,
        )
    }

    /// [`Self::unsafe_departures`] as far as departures from `earliest` to `latest` seconds go:
    /// intervals that end before `earliest` or start after `latest` may be missing. Pieces over
    /// before then, or not begun until the traversal would be over, cannot meet such a
    /// departure and are skipped before any distance is computed (a space-time search only asks
    /// about departures within its state's safe interval).
    #[allow(clippy::too_many_arguments)]
    pub fn unsafe_departures_within(
        &self,
        from: Point,
        to: Point,
        duration: f64,
        radius: f64,
        margin: f64,
        earliest: f64,
        latest: f64,
    ) -> Vec<Interval> {
        let mut intervals = Vec::new();
        let grow = radius + self.largest_radius + margin + PLANNING_SLACK;
        // Pieces over before the earliest departure, or not begun until the latest traversal
        // would be over (with the slack of the closed-form answers), cannot meet it: the index
        // skips them by the times filed with it (twice the slack: the same test, whatever the
        // rounding), and the exact test below is the one that decides.
        let during = (
            earliest - 2.0 * DEPARTURE_SLACK,
            latest + duration + 2.0 * DEPARTURE_SLACK,
        );
        self.for_each_near(from, to, grow, during, |reserved| {
            let reach = radius + reserved.radius + margin + PLANNING_SLACK;
            let piece = &reserved.piece;
            if piece.t1 + DEPARTURE_SLACK < earliest || piece.t0 - duration - DEPARTURE_SLACK > latest {
                return;
            }
            if !piece.far_from(from, to, reach) && segment_distance(from, to, piece.from, piece.to) < reach {
                intervals.extend(departure_conflict(piece, from, to, duration, reach));
            }
        });
        if let Some(base) = &self.base {
            let (shift, base) = (base.shift, &base.index);
            let shifted = base.unsafe_departures_within(
                from,
                to,
                duration,
                radius,
                margin,
                earliest + shift,
                latest + shift,
            );
            intervals.extend(
                shifted
                    .into_iter()
                    .filter_map(|interval| interval.shifted(-shift)),
            );
        }
        merge(intervals)
    }
}

/// Times (≥ 0) at which a disc standing at `point` is closer than `reach` metres to a disc moving
/// linearly from `other_from` at `t0` to `other_to` at `t1` seconds (`t1` may be infinite for a
/// disc parked at `other_from == other_to` from `t0` on), in closed form (the roots of the
/// squared distance's quadratic); `None` when it never is.
pub fn unsafe_times_against(
    point: Point,
    other_from: Point,
    other_to: Point,
    t0: f64,
    t1: f64,
    reach: f64,
) -> Option<Interval> {
    let piece = Piece {
        t0,
        t1,
        from: other_from,
        to: other_to,
    };
    let (start, end) = standing_conflict(&piece, point, reach)?;
    (end >= 0.0).then(|| Interval {
        start: start.max(0.0),
        end,
    })
}

/// Departure times (≥ 0, the end widened by 1e-6 s) at which traversing `from` → `to` in
/// `duration` seconds comes within `reach` metres of a disc moving linearly from `other_from`
/// at `t0` to `other_to` at `t1` seconds (`t1` may be infinite for a parked disc), in closed
/// form; `None` when no departure does. The conflicting departures of one linear piece form
/// one interval.
#[allow(clippy::too_many_arguments)]
pub fn unsafe_departures_against(
    from: Point,
    to: Point,
    duration: f64,
    other_from: Point,
    other_to: Point,
    t0: f64,
    t1: f64,
    reach: f64,
) -> Option<Interval> {
    let piece = Piece {
        t0,
        t1,
        from: other_from,
        to: other_to,
    };
    departure_conflict(&piece, from, to, duration, reach)
}

/// Minimum over the common time window of (squared distance − reach²) when departing at `depart`,
/// or `None` when the traversal and the piece do not overlap in time.
fn window_gap(piece: &Piece, from: Point, to: Point, duration: f64, reach: f64, depart: f64) -> Option<f64> {
    let start = depart.max(piece.t0);
    let end = (depart + duration).min(piece.t1);
    if start > end {
        return None;
    }
    let traveller = |t: f64| {
        if duration <= 0.0 {
            to
        } else {
            from + (to - from) * ((t - depart) / duration).clamp(0.0, 1.0)
        }
    };
    let approach = linear_closest_approach(
        traveller(start),
        traveller(end),
        piece.position(start),
        piece.position(end),
        start,
        end,
    );
    Some(approach.distance * approach.distance - reach * reach)
}

/// Departure times (≥ 0, the end widened by [`DEPARTURE_SLACK`]) at which traversing `from` →
/// `to` in `duration` seconds comes within `reach` metres of `piece` (closure of the conflict
/// set, so a grazing contact counts), in closed form ([`conflicting_departures`]); edges of zero
/// duration fall back to [`departure_conflict_by_search`].
fn departure_conflict(piece: &Piece, from: Point, to: Point, duration: f64, reach: f64) -> Option<Interval> {
    if duration <= 0.0 || !duration.is_finite() {
        return departure_conflict_by_search(piece, from, to, duration, reach);
    }
    let (first, last) = conflicting_departures(piece, from, to, duration, reach)?;
    (last >= 0.0).then(|| Interval {
        start: first.max(0.0),
        end: last + DEPARTURE_SLACK,
    })
}

/// Range [u_low, u_high] ⊆ [0, length] of the parameter u where |offset + rate · u| ≤ reach.
fn reach_range(offset: Vector2<f64>, rate: Vector2<f64>, reach: f64, length: f64) -> Option<(f64, f64)> {
    let a = rate.norm_squared();
    let b = offset.dot(&rate);
    let c = offset.norm_squared() - reach * reach;
    if a == 0.0 {
        return (c <= 0.0).then_some((0.0, length));
    }
    let discriminant = b * b - a * c;
    if discriminant < 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let low = ((-b - root) / a).max(0.0);
    let high = ((-b + root) / a).min(length);
    (low <= high).then_some((low, high))
}

/// Smallest and largest departure time d (seconds, unbounded) for which the traveller, at
/// `from + v (t − d)` for t in [d, d + duration], comes within `reach` metres of the piece at a
/// common time t.
///
/// With τ = t − t0 and δ = d − t0 the centre offset is A + B τ + C δ (A = from − piece start,
/// B = v − w, C = −v, w the piece velocity), and the common-time condition is the parallelogram
/// 0 ≤ τ ≤ T, δ ≤ τ ≤ δ + duration. Within reach is a convex quadratic region (an ellipse, or a
/// strip when B and C are parallel), so the conflicting (τ, δ) form a convex set whose extreme δ
/// lie on the parallelogram's edges or at the ellipse's own δ-extremes. A parked piece (from = to,
/// possibly unbounded in time) depends on τ − δ only: the traveller's along-edge time s = t − d
/// must be within reach, and d ranges over [t0 − s_high, t1 − s_low].
fn conflicting_departures(
    piece: &Piece,
    from: Point,
    to: Point,
    duration: f64,
    reach: f64,
) -> Option<(f64, f64)> {
    let velocity = (to - from) / duration;
    let parked = piece.from == piece.to || !piece.t0.is_finite() || !piece.t1.is_finite();
    if parked {
        let (low, high) = reach_range(from - piece.from, velocity, reach, duration)?;
        return Some((piece.t0 - high, piece.t1 - low));
    }
    let span = piece.t1 - piece.t0;
    let piece_velocity = (piece.to - piece.from) / span;
    let a = from - piece.from;
    let b = velocity - piece_velocity;
    let c = -velocity;
    // Edges of the parallelogram as (offset at u = 0, rate, length, δ at u = 0, dδ/du).
    let edges = [
        (a - c * duration, c, duration, -duration, 1.0),
        (
            a + b * span + c * (span - duration),
            c,
            duration,
            span - duration,
            1.0,
        ),
        (a, b + c, span, 0.0, 1.0),
        (a - c * duration, b + c, span, -duration, 1.0),
    ];
    let mut first = f64::INFINITY;
    let mut last = f64::NEG_INFINITY;
    for (offset, rate, length, delta_at_zero, delta_rate) in edges {
        if let Some((low, high)) = reach_range(offset, rate, reach, length) {
            for u in [low, high] {
                let delta = delta_at_zero + delta_rate * u;
                first = first.min(delta);
                last = last.max(delta);
            }
        }
    }
    let b_squared = b.norm_squared();
    if b_squared > 0.0 {
        let normal = Vector2::new(-b.y, b.x) / b_squared.sqrt();
        let c_across = c.dot(&normal);
        if c_across != 0.0 {
            for side in [-reach, reach] {
                let delta = (side - a.dot(&normal)) / c_across;
                let tau = -(b.dot(&c) * delta + a.dot(&b)) / b_squared;
                let tolerance = 1e-12 * (1.0 + span + duration + delta.abs());
                let inside = tau >= -tolerance
                    && tau <= span + tolerance
                    && delta <= tau + tolerance
                    && tau <= delta + duration + tolerance;
                if inside {
                    first = first.min(delta);
                    last = last.max(delta);
                }
            }
        }
    }
    (first <= last).then_some((piece.t0 + first, piece.t0 + last))
}

/// Departure conflict by golden-section search for the minimum gap and bisection for its ends
/// (the gap is convex in the departure time); the reference for [`conflicting_departures`].
fn departure_conflict_by_search(
    piece: &Piece,
    from: Point,
    to: Point,
    duration: f64,
    reach: f64,
) -> Option<Interval> {
    // Departures whose traversal overlaps the piece in time; beyond the finite ends of the
    // parked pieces the gap no longer changes, so the search range is bounded.
    let low = (piece.t0 - duration).max(0.0);
    let finite_high = if piece.t1.is_finite() {
        piece.t1
    } else {
        piece.t0.max(0.0) + duration
    };
    let high = finite_high.max(low);
    let gap = |depart: f64| window_gap(piece, from, to, duration, reach, depart).unwrap_or(f64::INFINITY);

    let (mut left, mut right) = (low, high);
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        if right - left <= 1e-9 * (1.0 + right.abs()) {
            break;
        }
        let probe_left = right - golden * (right - left);
        let probe_right = left + golden * (right - left);
        if gap(probe_left) <= gap(probe_right) {
            right = probe_right;
        } else {
            left = probe_left;
        }
    }
    let candidates = [low, high, 0.5 * (left + right)];
    let (minimiser, minimum) = candidates
        .iter()
        .map(|&t| (t, gap(t)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((low, f64::INFINITY));
    if minimum >= 0.0 {
        return None;
    }
    let boundary = |mut inside: f64, mut outside: f64| {
        for _ in 0..80 {
            let middle = 0.5 * (inside + outside);
            if gap(middle) < 0.0 {
                inside = middle;
            } else {
                outside = middle;
            }
        }
        outside
    };
    let start = if gap(low) < 0.0 {
        low
    } else {
        boundary(minimiser, low)
    };
    let end = if gap(high) < 0.0 {
        if piece.t1.is_finite() {
            high
        } else {
            f64::INFINITY
        }
    } else {
        boundary(minimiser, high)
    };
    Some(Interval {
        start: (start - DEPARTURE_SLACK).max(0.0),
        end: end + DEPARTURE_SLACK,
    })
}

/// Earliest time in [earliest, latest] outside all of the merged `blocked` intervals.
pub fn earliest_free_time(blocked: &[Interval], earliest: f64, latest: f64) -> Option<f64> {
    let mut candidate = earliest;
    for interval in blocked {
        if interval.end < candidate {
            continue;
        }
        if interval.start > candidate {
            break;
        }
        candidate = interval.end;
    }
    (candidate <= latest).then_some(candidate)
}

/// The same intervals up to `tolerance` seconds at each end (the tests' comparison of answers
/// from indexes whose times were shifted).
#[cfg(test)]
pub(crate) fn nearly_equal(first: &[Interval], second: &[Interval], tolerance: f64) -> bool {
    let close = |a: f64, b: f64| a == b || (a - b).abs() <= tolerance;
    first.len() == second.len()
        && first
            .iter()
            .zip(second)
            .all(|(a, b)| close(a.start, b.start) && close(a.end, b.end))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::TimedPoint;
    use crate::geometry::p;

    fn crossing_robot() -> MovingDisc {
        // Moves along y = 0 from x = -5 to x = 5 between t = 0 and t = 10 (1 m/s), then parks.
        let motion = Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: p(-5.0, 0.0),
            },
            TimedPoint {
                t: 10.0,
                point: p(5.0, 0.0),
            },
        ])
        .unwrap();
        MovingDisc::for_ever(motion, 0.5)
    }

    #[test]
    fn standing_next_to_a_passing_robot_is_unsafe_while_it_passes() {
        let unsafe_times = unsafe_times_at(p(0.0, 0.0), 0.5, &[crossing_robot()], 0.0);
        assert_eq!(unsafe_times.len(), 1);
        assert!((unsafe_times[0].start - 4.0).abs() < 1e-6 && (unsafe_times[0].end - 6.0).abs() < 1e-6);
        let safe = safe_intervals_at(p(0.0, 0.0), 0.5, &[crossing_robot()], 0.0);
        assert_eq!(safe.len(), 2);
        assert_eq!(safe[1].end, f64::INFINITY);
    }

    #[test]
    fn standing_at_the_parking_spot_is_unsafe_forever() {
        let safe = safe_intervals_at(p(5.0, 0.5), 0.2, &[crossing_robot()], 0.0);
        assert_eq!(safe.len(), 1);
        assert!(safe[0].end.is_finite());
    }

    #[test]
    fn crossing_the_path_is_unsafe_only_around_the_passing_time() {
        // Cross y = 0 at x = 0 going up from (0,-2) to (0,2) in 4 s: at mid-crossing t_d + 2.
        let blocked = unsafe_departures(p(0.0, -2.0), p(0.0, 2.0), 4.0, 0.5, &[crossing_robot()], 0.0);
        assert_eq!(blocked.len(), 1);
        let interval = blocked[0];
        assert!(interval.start > 0.5 && interval.start < 3.0, "{interval:?}");
        assert!(interval.end > 3.0 && interval.end < 6.0, "{interval:?}");
        let depart = earliest_free_time(&blocked, 0.0, 100.0).unwrap();
        assert_eq!(depart, 0.0);
        let later = earliest_free_time(&blocked, 3.0, 100.0).unwrap();
        assert!((later - interval.end).abs() < 1e-12);
        // Departing at the returned time keeps the discs apart (independent exact check).
        let traveller = Motion::new(vec![
            TimedPoint {
                t: later,
                point: p(0.0, -2.0),
            },
            TimedPoint {
                t: later + 4.0,
                point: p(0.0, 2.0),
            },
        ])
        .unwrap();
        let approach = crate::coordination::motion::closest_approach(&traveller, &crossing_robot().motion);
        assert!(approach.distance >= 1.0, "{approach:?}");
    }

    #[test]
    fn driving_into_a_parked_robot_is_unsafe_from_then_on() {
        let blocked = unsafe_departures(p(3.0, 0.0), p(5.0, 0.0), 2.0, 0.5, &[crossing_robot()], 0.0);
        assert_eq!(blocked.last().unwrap().end, f64::INFINITY);
    }

    #[test]
    fn merging_and_complement() {
        let merged = merge(vec![
            Interval { start: 3.0, end: 4.0 },
            Interval { start: 1.0, end: 2.0 },
            Interval { start: 1.5, end: 3.5 },
        ]);
        assert_eq!(merged, vec![Interval { start: 1.0, end: 4.0 }]);
        assert_eq!(
            complement(&merged),
            vec![
                Interval { start: 0.0, end: 1.0 },
                Interval {
                    start: 4.0,
                    end: f64::INFINITY
                }
            ]
        );
    }

    /// A motion through `steps` of (dt ≥ 0, x, y) starting at `t0` seconds.
    fn random_motion(t0: f64, steps: &[(f64, f64, f64)]) -> Motion {
        let mut t = t0;
        let points = steps
            .iter()
            .map(|&(dt, x, y)| {
                t += dt;
                TimedPoint { t, point: p(x, y) }
            })
            .collect();
        Motion::new(points).unwrap()
    }

    fn reserved_discs() -> impl proptest::strategy::Strategy<Value = Vec<MovingDisc>> {
        use proptest::prelude::*;
        let step = (prop_oneof![Just(0.0), 0.0..4.0f64], -8.0..8.0f64, -8.0..8.0f64);
        let until = prop_oneof![Just(f64::INFINITY), 0.0..30.0f64];
        let disc = (
            0.0..10.0f64,
            proptest::collection::vec(step, 1..6),
            0.1..0.6f64,
            until,
        )
            .prop_map(|(t0, steps, radius, until)| MovingDisc {
                motion: random_motion(t0, &steps),
                radius,
                until,
            });
        proptest::collection::vec(disc, 0..12)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]

        #[test]
        fn the_index_finds_exactly_the_conflicts_of_the_full_scan_also_within_a_window(
            reserved in reserved_discs(),
            from in (-9.0..9.0f64, -9.0..9.0f64),
            to in (-9.0..9.0f64, -9.0..9.0f64),
            speed in 0.5..2.0f64,
            radius in 0.1..0.6f64,
            margin in 0.0..0.3f64,
            earliest in 0.0..40.0f64,
            window in 0.0..40.0f64,
        ) {
            let index = ReservationIndex::new(&reserved);
            let (from, to) = (p(from.0, from.1), p(to.0, to.1));
            let duration = distance(from, to) / speed;
            for point in [from, to] {
                proptest::prop_assert_eq!(
                    index.unsafe_times_at(point, radius, margin),
                    unsafe_times_at(point, radius, &reserved, margin)
                );
            }
            proptest::prop_assert_eq!(
                index.unsafe_departures(from, to, duration, radius, margin),
                unsafe_departures(from, to, duration, radius, &reserved, margin)
            );
            for latest in [f64::INFINITY, earliest + window] {
                let within = |intervals: Vec<Interval>| -> Vec<Interval> {
                    intervals
                        .into_iter()
                        .filter(|interval| interval.end >= earliest && interval.start <= latest)
                        .map(|interval| Interval {
                            start: interval.start.max(earliest),
                            end: interval.end.min(latest),
                        })
                        .collect()
                };
                proptest::prop_assert_eq!(
                    within(index.unsafe_departures_within(from, to, duration, radius, margin, earliest, latest)),
                    within(index.unsafe_departures(from, to, duration, radius, margin))
                );
            }
        }
    }

    /// `disc` with every time `by` seconds later.
    fn later(disc: &MovingDisc, by: f64) -> MovingDisc {
        let points = disc
            .motion
            .points()
            .iter()
            .map(|point| TimedPoint {
                t: point.t + by,
                point: point.point,
            })
            .collect();
        MovingDisc {
            motion: Motion::new(points).unwrap(),
            radius: disc.radius,
            until: disc.until + by,
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]

        /// An index kept from another origin, with motions retired from it, answers like the
        /// full scan of the motions still in it, after the shift.
        #[test]
        fn a_shifted_base_with_retired_motions_answers_like_the_full_scan(
            reserved in reserved_discs(),
            retired in reserved_discs(),
            shift in 0.0..5000.0f64,
            kept_in_base in 0..13usize,
            from in (-9.0..9.0f64, -9.0..9.0f64),
            to in (-9.0..9.0f64, -9.0..9.0f64),
            radius in 0.1..0.6f64,
            margin in 0.0..0.3f64,
            earliest in 0.0..40.0f64,
            window in 0.0..40.0f64,
        ) {
            // The base holds the first `kept_in_base` motions (and the retired ones, taken out
            // again) from an origin `shift` seconds earlier; the rest are pushed on top.
            let split = kept_in_base.min(reserved.len());
            let mut base = ReservationIndex::with_reach(1.3);
            let mut numbers = Vec::new();
            for (index, disc) in reserved[..split].iter().enumerate() {
                if let Some(gone) = retired.get(index) {
                    numbers.push(base.push(&later(gone, shift)));
                }
                base.push(&later(disc, shift));
            }
            for disc in retired.iter().skip(split) {
                numbers.push(base.push(&later(disc, shift)));
            }
            for range in numbers {
                base.retire(range);
            }
            let base = ShiftedIndex { index: std::sync::Arc::new(base), shift };
            let mut index = ReservationIndex::on_base(1.3, base);
            for disc in &reserved[split..] {
                index.push(disc);
            }
            let (from, to) = (p(from.0, from.1), p(to.0, to.1));
            let duration = distance(from, to);
            for point in [from, to] {
                let (kept, scanned) = (index.unsafe_times_at(point, radius, margin), unsafe_times_at(point, radius, &reserved, margin));
                proptest::prop_assert!(nearly_equal(&kept, &scanned, 1e-6), "{kept:?} {scanned:?}");
            }
            let latest = earliest + window;
            let kept = index.unsafe_departures_within(from, to, duration, radius, margin, earliest, latest);
            let scanned = ReservationIndex::new(&reserved).unsafe_departures_within(from, to, duration, radius, margin, earliest, latest);
            proptest::prop_assert!(nearly_equal(&kept, &scanned, 1e-6), "{kept:?} {scanned:?}");
        }
    }

    #[test]
    fn segment_distances() {
        let d = segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(1.0, -1.0), p(1.0, 1.0));
        assert_eq!(d, 0.0);
        let d = segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(3.0, 1.0), p(5.0, 1.0));
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
        let d = segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(1.0, 0.5), p(1.0, 0.5));
        assert!((d - 0.5).abs() < 1e-12);
        assert_eq!(
            segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(1.0, 0.0), p(3.0, 0.0)),
            0.0
        );
    }

    #[test]
    fn the_index_of_nothing_reports_nothing() {
        let index = ReservationIndex::new(&[]);
        assert!(index.unsafe_times_at(p(0.0, 0.0), 0.5, 0.1).is_empty());
        assert!(index
            .unsafe_departures(p(0.0, 0.0), p(1.0, 0.0), 1.0, 0.5, 0.1)
            .is_empty());
    }

    #[test]
    fn a_disc_is_gone_after_its_reservation_ends() {
        let parked = MovingDisc {
            motion: Motion::parked(p(0.0, 0.0)),
            radius: 0.5,
            until: 5.0,
        };
        let unsafe_times = unsafe_times_at(p(0.0, 0.0), 0.5, std::slice::from_ref(&parked), 0.0);
        assert_eq!(unsafe_times.len(), 1);
        assert_eq!(unsafe_times[0].start, 0.0);
        assert!((unsafe_times[0].end - 5.0).abs() < 1e-6, "{unsafe_times:?}");
        let for_ever = MovingDisc::for_ever(Motion::parked(p(0.0, 0.0)), 0.5);
        assert_eq!(
            unsafe_times_at(p(0.0, 0.0), 0.5, &[for_ever], 0.0)[0].end,
            f64::INFINITY
        );
    }

    #[test]
    fn a_reservation_released_mid_motion_frees_the_rest_of_its_path() {
        let mut crossing = crossing_robot();
        let last = crossing.motion.points().last().copied().unwrap();
        crossing.until = last.t / 2.0;
        let goal_times = unsafe_times_at(last.point, 0.3, std::slice::from_ref(&crossing), 0.0);
        assert!(goal_times.is_empty(), "{goal_times:?}");
        let index = ReservationIndex::new(std::slice::from_ref(&crossing));
        assert!(index.unsafe_times_at(last.point, 0.3, 0.0).is_empty());
        let first = crossing.motion.points()[0].point;
        assert!(!unsafe_times_at(first, 0.3, &[crossing], 0.0).is_empty());
    }

    #[test]
    fn a_long_piece_in_many_cells_is_reported_once() {
        let mut reserved = vec![crossing_robot()];
        reserved
            .extend((0..40).map(|k| MovingDisc::for_ever(Motion::parked(p(-20.0 + k as f64, 30.0)), 0.3)));
        let index = ReservationIndex::new(&reserved);
        let mut visits = 0;
        index.for_each_near(
            p(-6.0, -1.0),
            p(6.0, 1.0),
            1.0,
            (f64::NEG_INFINITY, f64::INFINITY),
            |piece| {
                if piece.piece.from != piece.piece.to {
                    visits += 1;
                }
            },
        );
        assert_eq!(visits, 1);
    }

    fn random_piece(moving: bool, t0: f64, span: f64, from: (f64, f64), to: (f64, f64)) -> Piece {
        if moving {
            Piece {
                t0,
                t1: t0 + span,
                from: p(from.0, from.1),
                to: p(to.0, to.1),
            }
        } else {
            Piece {
                t0: if span > 2.0 { f64::NEG_INFINITY } else { t0 },
                t1: if span < 1.0 { f64::INFINITY } else { t0 + span },
                from: p(from.0, from.1),
                to: p(from.0, from.1),
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 2000, ..Default::default() })]

        #[test]
        fn closed_form_departure_conflicts_match_the_search(
            moving in proptest::bool::ANY,
            t0 in 0.0..20.0f64,
            span in 0.1..8.0f64,
            piece_from in (-4.0..4.0f64, -4.0..4.0f64),
            piece_to in (-4.0..4.0f64, -4.0..4.0f64),
            from in (-4.0..4.0f64, -4.0..4.0f64),
            to in (-4.0..4.0f64, -4.0..4.0f64),
            duration in 0.2..6.0f64,
            reach in 0.2..1.5f64,
        ) {
            let piece = random_piece(moving, t0, span, piece_from, piece_to);
            let (from, to) = (p(from.0, from.1), p(to.0, to.1));
            let closed = departure_conflict(&piece, from, to, duration, reach);
            let searched = departure_conflict_by_search(&piece, from, to, duration, reach);
            let width = |interval: &Option<Interval>| interval.map_or(0.0, |i| i.end - i.start);
            match (closed, searched) {
                (Some(c), Some(s)) => {
                    proptest::prop_assert!((c.start - s.start).abs() < 1e-4, "{c:?} {s:?}");
                    proptest::prop_assert!(
                        c.end == s.end || (c.end - s.end).abs() < 1e-4,
                        "{c:?} {s:?}"
                    );
                }
                (None, None) => {}
                _ => proptest::prop_assert!(
                    width(&closed).max(width(&searched)) < 1e-3,
                    "{closed:?} {searched:?}"
                ),
            }
        }
    }
}
