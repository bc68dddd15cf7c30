//! The payloads of the vehicle streams (api/zenoh.md, "Streaming control").

use serde::{Deserialize, Serialize};

use crate::api::{ApiError, PlanReply, StateSpec, WorldSpec};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::server::intents;
use crate::vehicle::Vehicle;
use crate::world::Announced;

/// The payload of `<prefix>/vehicle/<id>/state`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateMessage {
    pub state: StateSpec,
    /// Echoed in the command (or error) that answers this state; must increase.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    /// When the state was measured, seconds since the Unix epoch (UTC). A state older than the
    /// instance's maximum age (or as far in the future: the clocks disagree) is not planned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp: Option<f64>,
    /// The version of the context this message sets (with goal, world, vehicle or planner) or
    /// assumes (without them). An instance holding another version refuses to plan, naming
    /// `context`, so that a takeover never plans silently against an older world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub context: Option<u64>,
    /// The local frame's zero on the WGS84 ellipsoid (as /v1/plan's `origin`), held with the
    /// context: later states may give positions in latitude and longitude without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<crate::geo::Origin>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Goal>,
    /// Waypoints flown through in order (the goal, left out, is the last): held with the context,
    /// which passes them one by one as the states come within their radii.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<Vec<Goal>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<WorldSpec>,
    /// What the vehicle's sensors see now (occupancy grids, scans, point sets): replaces the sensed
    /// obstacles of the stored world, whose drawn shapes and bounds stay, so that a new scan or
    /// costmap each cycle does not resend the world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensed: Option<Vec<crate::api::ObstacleSpec>>,
    /// New values for a block of the stored world's occupancy grid, as a costmap publishes its
    /// changes: applied after `world` and `sensed`, the rest of the grid kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid_update: Option<GridUpdate>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<Vehicle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<PlannerParams>,
}

impl StateMessage {
    /// Whether the message sets any part of the vehicle's context.
    pub fn sets_context(&self) -> bool {
        self.goal.is_some()
            || self.route.is_some()
            || self.origin.is_some()
            || self.world.is_some()
            || self.sensed.is_some()
            || self.grid_update.is_some()
            || self.vehicle.is_some()
            || self.planner.is_some()
    }
}

/// A block of new cell values for one occupancy grid of a stored world, in
/// map_msgs/OccupancyGridUpdate's layout: cells `x..x + width` along i (north) and `y..y + height`
/// along j (east), `data[row * width + column]` as the grid's own data (0-100, -1 unknown; base64 or
/// an array). `grid` picks the world's grid by its order among the world's occupancy grids (0,
/// the first, by default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridUpdate {
    #[serde(default)]
    pub grid: usize,
    pub x: usize,
    pub y: usize,
    pub width: usize,
    pub height: usize,
    pub data: crate::world::GridData,
}

impl GridUpdate {
    /// Writes the block into `world`'s grid, or names the field at fault and leaves it alone.
    pub fn apply(&self, world: &mut WorldSpec) -> Result<(), ApiError> {
        use crate::world::ObstacleShape;
        let grids = world.obstacles.iter().filter(|o| matches!(o.shape, ObstacleShape::OccupancyGrid { .. })).count();
        let Some(shape) = world
            .obstacles
            .iter_mut()
            .map(|o| &mut o.shape)
            .filter(|s| matches!(s, ObstacleShape::OccupancyGrid { .. }))
            .nth(self.grid)
        else {
            let text = format!("the stored world has {grids} occupancy grids; `grid` counts them from 0");
            return Err(ApiError::invalid("grid_update.grid", text));
        };
        let ObstacleShape::OccupancyGrid { width, height, data, .. } = shape else { unreachable!("filtered") };
        if self.x.checked_add(self.width).is_none_or(|end| end > *width) {
            let text = format!("x + width is {} but the grid is {width} cells wide", self.x.saturating_add(self.width));
            return Err(ApiError::invalid("grid_update.width", text));
        }
        if self.y.checked_add(self.height).is_none_or(|end| end > *height) {
            let text =
                format!("y + height is {} but the grid is {height} cells high", self.y.saturating_add(self.height));
            return Err(ApiError::invalid("grid_update.height", text));
        }
        if self.data.0.len() != self.width * self.height {
            let text = format!("{} cells for a {} x {} block", self.data.0.len(), self.width, self.height);
            return Err(ApiError::invalid("grid_update.data", text));
        }
        if let Some(k) = self.data.0.iter().position(|&v| !(-1..=100).contains(&v)) {
            let text = format!("cell {k} is {}: occupancy is 0 to 100, or -1 for unknown", self.data.0[k]);
            return Err(ApiError::invalid("grid_update.data", text));
        }
        for (row, cells) in self.data.0.chunks_exact(self.width.max(1)).enumerate() {
            let start = (self.y + row) * *width + self.x;
            data.0[start..start + self.width].copy_from_slice(cells);
        }
        Ok(())
    }
}

/// The payload of `<prefix>/vehicle/<id>/command`: the /v1/plan reply with the state's `seq`, the
/// context version it was planned against, and who planned it.
#[derive(Serialize)]
pub struct CommandMessage<'a> {
    #[serde(flatten)]
    pub reply: &'a PlanReply,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub context: Option<u64>,
    /// The instance that planned it.
    pub instance: &'a str,
}

/// The payload of `<prefix>/vehicle/<id>/error`: the contract's error body with the same fields.
#[derive(Serialize)]
pub struct ErrorMessage<'a> {
    pub error: &'a ApiError,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    pub instance: &'a str,
}

/// The payload of `<prefix>/vehicle/<id>/intent`: where the vehicle will be if it flies its newest
/// command for one control period and then brakes (`server::intents`). The owner of a
/// vehicle publishes one with each command; anyone else may publish them for aircraft the service
/// does not plan (a manned aircraft's track), and every instance plans its vehicles around them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntentMessage {
    /// When the vehicle is at `path[0]`, Unix seconds (UTC).
    pub stamp: f64,
    /// Seconds between points.
    pub dt: f64,
    /// Footprint radius, m.
    pub radius: f64,
    /// Centre positions `[north, east]`, m, one per `dt` from `stamp`; at rest at the last.
    pub path: Vec<[f64; 2]>,
    /// The origin of the local frame the path is in (the vehicle's context's). Left out: the frame
    /// of whoever plans among it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<crate::geo::Origin>,
    /// The seq of the state this answers, when planned by an instance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    /// The instance that planned it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
}

impl IntentMessage {
    /// The path it announces, checked (`server::intents::checked`), on the Unix clock.
    pub fn checked(&self) -> Result<Announced, ApiError> {
        if let Some(o) = &self.origin {
            crate::api::located::latitude("origin.lat", o.lat)?;
            crate::api::located::longitude("origin.lon", o.lon)?;
            crate::api::validate::finite("origin.alt", o.alt)?;
        }
        intents::checked(self.stamp, self.dt, self.radius, &self.path)
    }
}

/// Heap bytes a stored world holds, to charge against the context store's budget.
pub fn world_bytes(w: &WorldSpec) -> usize {
    use crate::world::ObstacleShape;
    let vertices: usize = w
        .obstacles
        .iter()
        .map(|o| match &o.shape {
            ObstacleShape::Polygon { vertices, holes } => vertices.len() + holes.iter().map(Vec::len).sum::<usize>(),
            ObstacleShape::Points { points } => points.len(),
            ObstacleShape::Scan { ranges, .. } => ranges.len(),
            _ => 0,
        })
        .sum();
    let cells: usize = w
        .obstacles
        .iter()
        .map(|o| if let ObstacleShape::OccupancyGrid { data, .. } = &o.shape { data.0.len() } else { 0 })
        .sum();
    std::mem::size_of::<WorldSpec>()
        + w.obstacles.len() * std::mem::size_of::<crate::api::ObstacleSpec>()
        + vertices * std::mem::size_of::<[f64; 2]>()
        + cells
}
