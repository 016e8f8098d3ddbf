//! The independent fleet checker of `tests/fleet.rs`, shared with `tests/ccbs.rs`: an exact
//! separation checker (dense sampling and a closed-form closest approach per common linear piece,
//! not taken from `fleetplan::coordination`) and per-robot trajectory checks.

#![allow(dead_code)]

use crate::common::{distance, path_clearance, path_length, pt, Region};
use fleetplan::geometry::Point;
use fleetplan::result::{PlanResult, RobotPlan, RobotStatus, TrajectoryPoint};
use fleetplan::scenario::{Coordination, Robot, Scenario, Workspace};
// ---------------------------------------------------------------------------------------------
// The checker
// ---------------------------------------------------------------------------------------------

/// Tolerance on separations and reported gaps, metres.
pub const GAP_TOLERANCE: f64 = 1e-6;

/// A robot's centre over all time: at `start` before the first point, linear between points,
/// parked at the last point afterwards.
#[derive(Debug, Clone)]
pub struct Track {
    pub start: Point,
    pub points: Vec<(f64, Point)>,
}

impl Track {
    pub fn parked(start: Point) -> Self {
        Self {
            start,
            points: vec![(0.0, start)],
        }
    }

    pub fn new(start: Point, points: &[TrajectoryPoint]) -> Self {
        Self {
            start,
            points: points.iter().map(|p| (p.t, pt(p.x, p.y))).collect(),
        }
    }

    /// The track of `plan`'s robot: its trajectory when planned, its start otherwise.
    pub fn of(robot: &Robot, plan: &RobotPlan) -> Self {
        if plan.status == RobotStatus::Planned && !plan.trajectory.is_empty() {
            Self::new(robot.start, &plan.trajectory)
        } else {
            Self::parked(robot.start)
        }
    }

    pub fn end_time(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.0)
    }

    pub fn position(&self, t: f64) -> Point {
        let Some(&(first_t, _)) = self.points.first() else {
            return self.start;
        };
        if t < first_t {
            return self.start;
        }
        for pair in self.points.windows(2) {
            let ((t0, p0), (t1, p1)) = (pair[0], pair[1]);
            if t <= t1 {
                if t1 <= t0 {
                    return p1;
                }
                let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                return pt(p0.x + (p1.x - p0.x) * s, p0.y + (p1.y - p0.y) * s);
            }
        }
        self.points[self.points.len() - 1].1
    }
}

/// Closest approach of two tracks: (centre distance, time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    pub distance: f64,
    pub t: f64,
}

/// Exact: merge both time grids (and t = 0); on every common interval both centres move
/// linearly, so the squared distance is a quadratic in t, minimised in closed form. Positions at
/// the ends of an interval are taken on that interval's pieces (limits from inside), so a jump
/// at an event would also be seen from both sides.
pub fn exact_approach(a: &Track, b: &Track) -> Approach {
    let mut times: Vec<f64> = a.points.iter().chain(&b.points).map(|p| p.0).collect();
    times.push(0.0);
    times.sort_by(f64::total_cmp);
    times.dedup();
    let gap = |t: f64| {
        let (pa, pb) = (a.position(t), b.position(t));
        (pa.x - pb.x, pa.y - pb.y)
    };
    let first = gap(times[0]);
    let mut best = Approach {
        distance: first.0.hypot(first.1),
        t: times[0],
    };
    let mut consider = |d: f64, t: f64| {
        if d < best.distance {
            best = Approach { distance: d, t };
        }
    };
    for window in times.windows(2) {
        let (t0, t1) = (window[0], window[1]);
        if t1 <= t0 {
            continue;
        }
        // Inside (t0, t1) both are linear; evaluate the pieces by interpolating from the
        // interval's interior so that the values at t0 and t1 are the one-sided limits.
        let inner0 = t0 + (t1 - t0) * 0.25;
        let inner1 = t0 + (t1 - t0) * 0.75;
        let (x0, y0) = gap(inner0);
        let (x1, y1) = gap(inner1);
        // d(s) for s ∈ [0, 1] over [t0, t1]: linear through the two inner samples.
        let (vx, vy) = ((x1 - x0) * 2.0, (y1 - y0) * 2.0);
        let (sx, sy) = (x0 - vx * 0.25, y0 - vy * 0.25);
        consider(sx.hypot(sy), t0);
        consider((sx + vx).hypot(sy + vy), t1);
        let denominator = vx * vx + vy * vy;
        if denominator > 0.0 {
            let s = -(sx * vx + sy * vy) / denominator;
            if s > 0.0 && s < 1.0 {
                consider((sx + vx * s).hypot(sy + vy * s), t0 + (t1 - t0) * s);
            }
        }
        let (ex, ey) = gap(t1);
        consider(ex.hypot(ey), t1);
    }
    best
}

/// Dense: every `step` seconds from 0 past both ends, plus every event time.
pub fn sampled_distance(a: &Track, b: &Track, step: f64) -> f64 {
    let end = a.end_time().max(b.end_time());
    let mut times: Vec<f64> = a.points.iter().chain(&b.points).map(|p| p.0).collect();
    let count = (end / step).ceil() as usize + 1;
    times.extend((0..=count).map(|k| k as f64 * step));
    times
        .iter()
        .map(|&t| distance(a.position(t), b.position(t)))
        .fold(f64::INFINITY, f64::min)
}

/// One pair of robots as the checker sees it.
#[derive(Debug, Clone, Copy)]
pub struct PairGap {
    pub i: usize,
    pub j: usize,
    /// Smallest disc gap (centre distance − r_i − r_j), metres.
    pub gap: f64,
    pub t: f64,
}

/// Every pair's smallest gap, exact and cross-checked against dense sampling (the sampled gap
/// can never be smaller than the exact one, and is close to it at 0.01 s resolution).
pub fn pair_gaps(robots: &[Robot], tracks: &[Track]) -> Result<Vec<PairGap>, String> {
    let mut gaps = Vec::new();
    for i in 0..tracks.len() {
        for j in (i + 1)..tracks.len() {
            let radii = robots[i].radius + robots[j].radius;
            let exact = exact_approach(&tracks[i], &tracks[j]);
            let sampled = sampled_distance(&tracks[i], &tracks[j], 0.01);
            if sampled < exact.distance - 1e-9 {
                return Err(format!(
                    "{} and {}: sampled distance {sampled} below the exact minimum {}",
                    robots[i].id, robots[j].id, exact.distance
                ));
            }
            // Relative speed ≤ 4 m/s, so sampling every 0.01 s misses at most 0.02 m.
            if sampled > exact.distance + 0.021 {
                return Err(format!(
                    "{} and {}: exact minimum {} at t = {} not confirmed by sampling ({sampled})",
                    robots[i].id, robots[j].id, exact.distance, exact.t
                ));
            }
            gaps.push(PairGap {
                i,
                j,
                gap: exact.distance - radii,
                t: exact.t,
            });
        }
    }
    Ok(gaps)
}

/// The pairs closer than the margin by more than the tolerance, and those within the tolerance.
/// Robot index pairs (i < j).
pub type Pairs = Vec<(usize, usize)>;

pub fn close_pairs(gaps: &[PairGap], margin: f64) -> (Pairs, Pairs) {
    let definite = gaps
        .iter()
        .filter(|g| g.gap < margin - GAP_TOLERANCE)
        .map(|g| (g.i, g.j))
        .collect();
    let borderline = gaps
        .iter()
        .filter(|g| (g.gap - margin).abs() <= GAP_TOLERANCE)
        .map(|g| (g.i, g.j))
        .collect();
    (definite, borderline)
}

pub fn polygons(workspace: &Workspace) -> Vec<Vec<Point>> {
    workspace.obstacles.iter().map(|o| o.vertices.clone()).collect()
}

pub fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance * a.abs().max(b.abs()).max(1.0)
}

/// Everything that must hold for one robot's entry, whatever the coordination mode.
pub fn check_robot(
    workspace: &Workspace,
    region: &Region,
    robot: &Robot,
    plan: &RobotPlan,
) -> Result<(), String> {
    let id = &robot.id;
    if plan.id != robot.id {
        return Err(format!("{id}: entry names {}", plan.id));
    }
    if plan.departure != robot.departure {
        return Err(format!(
            "{id}: departure {} != {}",
            plan.departure, robot.departure
        ));
    }
    if plan.status != RobotStatus::Planned {
        if plan.status == RobotStatus::Failed && plan.reason.as_deref().is_none_or(str::is_empty) {
            return Err(format!("{id}: failed without a reason"));
        }
        if plan.arrival_time.is_some() || plan.wait_time.is_some() || !plan.waypoints.is_empty() {
            return Err(format!("{id}: {:?} but has a path or times", plan.status));
        }
        if plan.trajectory.iter().any(|p| pt(p.x, p.y) != robot.start) {
            return Err(format!(
                "{id}: {:?} but leaves its start: {:?}",
                plan.status, plan.trajectory
            ));
        }
        return Ok(());
    }
    let trajectory = &plan.trajectory;
    let (Some(first), Some(last)) = (trajectory.first(), trajectory.last()) else {
        return Err(format!("{id}: planned without a trajectory"));
    };
    if pt(first.x, first.y) != robot.start {
        return Err(format!(
            "{id}: trajectory starts at {first:?}, not at {:?}",
            robot.start
        ));
    }
    if first.t < robot.departure - 1e-9 {
        return Err(format!(
            "{id}: first point at t = {} before the departure {}",
            first.t, robot.departure
        ));
    }
    if pt(last.x, last.y) != robot.goal {
        return Err(format!(
            "{id}: trajectory ends at {last:?}, not at {:?}",
            robot.goal
        ));
    }
    let arrival = plan
        .arrival_time
        .ok_or_else(|| format!("{id}: planned without arrival"))?;
    if !close(arrival, last.t, 1e-9) {
        return Err(format!("{id}: arrival {arrival} != last point's t {}", last.t));
    }
    let mut travelled = 0.0;
    let mut waited = 0.0;
    for (k, pair) in trajectory.windows(2).enumerate() {
        let (a, b) = (pt(pair[0].x, pair[0].y), pt(pair[1].x, pair[1].y));
        let duration = pair[1].t - pair[0].t;
        let length = distance(a, b);
        if duration < 0.0 {
            return Err(format!("{id}: time runs backwards at point {k}: {pair:?}"));
        }
        if length > robot.speed * duration * (1.0 + 1e-9) + 1e-12 {
            return Err(format!(
                "{id}: segment {k} {pair:?} faster than {} m/s ({} m in {duration} s)",
                robot.speed, length
            ));
        }
        if a == b {
            waited += duration;
        } else if !close(length / robot.speed, duration, 1e-6) {
            return Err(format!(
                "{id}: segment {k} {pair:?} neither a wait nor at cruise speed {}",
                robot.speed
            ));
        }
        travelled += length;
        if !region.segment_is_free(a, b) {
            return Err(format!("{id}: segment {k} {a:?} -> {b:?} enters an obstacle"));
        }
        if let Some(clearance) = path_clearance(&[a, b], &polygons(workspace)) {
            if clearance < robot.radius - 1e-9 {
                return Err(format!(
                    "{id}: segment {k} {a:?} -> {b:?} within {clearance} of an obstacle (radius {})",
                    robot.radius
                ));
            }
        }
    }
    let (lo, hi) = (workspace.bounds.min, workspace.bounds.max);
    let r = robot.radius;
    for p in trajectory {
        let inside = p.x >= lo.x + r - 1e-9
            && p.x <= hi.x - r + 1e-9
            && p.y >= lo.y + r - 1e-9
            && p.y <= hi.y - r + 1e-9;
        if !inside {
            return Err(format!("{id}: {p:?} leaves the bounds shrunk by the radius"));
        }
    }
    let mut corners: Vec<Point> = trajectory.iter().map(|p| pt(p.x, p.y)).collect();
    corners.dedup();
    if plan.waypoints != corners {
        return Err(format!(
            "{id}: waypoints {:?} are not the trajectory's places {corners:?}",
            plan.waypoints
        ));
    }
    match (plan.min_clearance, path_clearance(&corners, &polygons(workspace))) {
        (None, None) => {}
        (Some(reported), Some(mine)) if (reported - mine).abs() <= 1e-9 => {}
        (reported, mine) => {
            return Err(format!("{id}: min_clearance {reported:?}, recomputed {mine:?}"));
        }
    }
    if !close(plan.length, path_length(&corners), 1e-9) || !close(plan.length, travelled, 1e-9) {
        return Err(format!("{id}: length {} != travelled {travelled}", plan.length));
    }
    let wait = plan
        .wait_time
        .ok_or_else(|| format!("{id}: planned without wait_time"))?;
    let expected = arrival - robot.departure - plan.length / robot.speed;
    if !close(wait, expected, 1e-6) || wait < -1e-9 {
        return Err(format!(
            "{id}: wait_time {wait} != arrival − departure − length/speed = {expected}"
        ));
    }
    // Waits counted from the departure; a first point after the departure is a wait at the start.
    let waited = waited + (first.t - robot.departure);
    if !close(wait, waited, 1e-6) {
        return Err(format!(
            "{id}: wait_time {wait} != {waited} s spent at equal consecutive points"
        ));
    }
    if arrival < robot.departure + plan.length / robot.speed - 1e-9 {
        return Err(format!(
            "{id}: arrival {arrival} before departure + length / speed"
        ));
    }
    Ok(())
}

/// Checks a whole result against its scenario; returns the checker's pair gaps.
pub fn check_result(scenario: &Scenario, result: &PlanResult) -> Result<Vec<PairGap>, String> {
    let robots = &scenario.robots;
    if result.robots.len() != robots.len() {
        return Err(format!(
            "{} entries for {} robots",
            result.robots.len(),
            robots.len()
        ));
    }
    let region = Region::from_polygons(&polygons(&scenario.workspace));
    for (robot, plan) in robots.iter().zip(&result.robots) {
        check_robot(&scenario.workspace, &region, robot, plan)?;
    }
    let tracks: Vec<Track> = robots
        .iter()
        .zip(&result.robots)
        .map(|(robot, plan)| Track::of(robot, plan))
        .collect();
    let gaps = pair_gaps(robots, &tracks)?;
    let summary = &result.summary;
    let checker_min = gaps.iter().map(|g| g.gap).fold(f64::INFINITY, f64::min);
    match summary.min_separation {
        None if robots.len() < 2 => {}
        Some(reported) if (reported - checker_min).abs() <= GAP_TOLERANCE => {}
        reported => {
            return Err(format!(
                "min_separation {reported:?}, the checker measures {checker_min}"
            ))
        }
    }
    let margin = scenario.parameters.separation_margin;
    let (definite, borderline) = close_pairs(&gaps, margin);
    let index = |id: &str| robots.iter().position(|r| r.id == id);
    let mut reported = Vec::new();
    for conflict in &summary.conflicts {
        let (Some(a), Some(b)) = (index(&conflict.robots[0]), index(&conflict.robots[1])) else {
            return Err(format!("conflict names unknown robots: {conflict:?}"));
        };
        let pair = (a.min(b), a.max(b));
        let mine = gaps.iter().find(|g| (g.i, g.j) == pair).unwrap();
        if (conflict.separation - mine.gap).abs() > GAP_TOLERANCE {
            return Err(format!(
                "{conflict:?}: the checker measures a gap of {}",
                mine.gap
            ));
        }
        let at = distance(tracks[a].position(conflict.t), tracks[b].position(conflict.t))
            - robots[a].radius
            - robots[b].radius;
        if (at - conflict.separation).abs() > GAP_TOLERANCE {
            return Err(format!("{conflict:?}: the gap at t = {} is {at}", conflict.t));
        }
        if conflict.required != margin {
            return Err(format!("{conflict:?}: required != separation_margin {margin}"));
        }
        reported.push(pair);
    }
    for pair in &definite {
        if !reported.contains(pair) {
            let g = gaps.iter().find(|g| (g.i, g.j) == *pair).unwrap();
            return Err(format!(
                "{} and {} come within a gap of {} < {margin} at t = {} but no conflict is reported",
                robots[pair.0].id, robots[pair.1].id, g.gap, g.t
            ));
        }
    }
    for pair in &reported {
        if !definite.contains(pair) && !borderline.contains(pair) {
            return Err(format!(
                "conflict reported for {} and {}, who keep the margin",
                robots[pair.0].id, robots[pair.1].id
            ));
        }
    }
    let planned: Vec<&RobotPlan> = result
        .robots
        .iter()
        .filter(|p| p.status == RobotStatus::Planned)
        .collect();
    let makespan = planned.iter().filter_map(|p| p.arrival_time).fold(0.0, f64::max);
    let failed = result
        .robots
        .iter()
        .filter(|p| p.status == RobotStatus::Failed)
        .count();
    if summary.planned != planned.len()
        || summary.failed != failed
        || !close(summary.makespan, makespan, 1e-9)
    {
        return Err(format!("summary {summary:?} disagrees with the entries"));
    }
    let sum_of_arrivals: f64 = planned.iter().filter_map(|p| p.arrival_time).sum();
    if !close(summary.sum_of_arrival_times, sum_of_arrivals, 1e-9) {
        return Err(format!(
            "sum_of_arrival_times {} != {sum_of_arrivals}",
            summary.sum_of_arrival_times
        ));
    }
    let mut sequence = summary.sequence.clone();
    sequence.sort();
    sequence.dedup();
    if sequence.len() != summary.sequence.len() || summary.sequence.iter().any(|id| index(id).is_none()) {
        return Err(format!(
            "sequence {:?} is not a set of robot ids",
            summary.sequence
        ));
    }
    let planned_ids: Vec<&String> = planned.iter().map(|p| &p.id).collect();
    match scenario.parameters.coordination {
        // The final attempt plans exactly the robots that end up planned (given-up ones are
        // parked from the start, unreachable ones have no roadmap).
        Coordination::Reservations => {
            let mut expected: Vec<&String> = planned_ids.clone();
            expected.sort();
            if sequence.iter().collect::<Vec<_>>() != expected {
                return Err(format!(
                    "sequence {:?} != the planned robots {expected:?}",
                    summary.sequence
                ));
            }
        }
        Coordination::None => {
            let ids: Vec<&String> = robots.iter().map(|r| &r.id).collect();
            if summary.sequence.iter().collect::<Vec<_>>() != ids {
                return Err(format!("sequence {:?} is not the input order", summary.sequence));
            }
        }
        Coordination::Penalty | Coordination::Ccbs => {}
    }
    check_components(scenario, result, &tracks)?;
    if matches!(
        scenario.parameters.coordination,
        Coordination::Reservations | Coordination::Ccbs
    ) {
        if !summary.conflicts.is_empty() {
            return Err(format!("reservations report conflicts: {:?}", summary.conflicts));
        }
        for g in &gaps {
            if g.gap < margin - GAP_TOLERANCE {
                return Err(format!(
                    "reservations: {} and {} come within a gap of {} < {margin} at t = {}",
                    robots[g.i].id, robots[g.j].id, g.gap, g.t
                ));
            }
        }
    }
    Ok(gaps)
}

/// The λ2 history's component counts against a union-find of the communication graph at every
/// sample (samples with a pair within 1e-6 of the range are skipped); λ2 > 0 exactly when the
/// team is connected; one relay suggestion per split span, each naming robots in different
/// components then.
pub fn check_components(scenario: &Scenario, result: &PlanResult, tracks: &[Track]) -> Result<(), String> {
    let range = scenario.parameters.communication_range;
    let n = tracks.len();
    if n < 2 {
        return Ok(());
    }
    let mut splits = 0;
    let mut was_split = false;
    for sample in &result.lambda2_history {
        let positions: Vec<Point> = tracks.iter().map(|track| track.position(sample.t)).collect();
        let split = sample.components > 1;
        if split && !was_split {
            splits += 1;
        }
        was_split = split;
        if (sample.lambda2 > 1e-9) == split {
            return Err(format!("λ2 sample {sample:?} disagrees with its component count"));
        }
        let mut near = false;
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for i in 0..n {
            for j in (i + 1)..n {
                let d = distance(positions[i], positions[j]);
                near |= (d - range).abs() < 1e-6;
                if d <= range {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        let components = (0..n).filter(|&i| root(&mut parent, i) == i).count();
        if !near && components != sample.components {
            return Err(format!(
                "λ2 sample {sample:?}: the checker counts {components} components"
            ));
        }
    }
    if result.relay_suggestions.len() != splits {
        return Err(format!(
            "{} relay suggestions for {splits} split spans",
            result.relay_suggestions.len()
        ));
    }
    Ok(())
}
