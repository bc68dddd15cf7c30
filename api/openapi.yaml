openapi: 3.1.0
info:
  title: hybrid-dwa planning service
  version: 0.1.0
  description: |
    Hybrid dynamic window approach (hybrid DWA) planning for VTOL UAVs. Frames and units: world
    frame is local NED in the plane, `x` north and `y` east in metres; `heading` in radians from
    north, positive clockwise; body velocity `[vx, vy, omega]` in m/s, m/s, rad/s. SI units and
    radians everywhere. Every optional field takes the paper's default (Table 1 and 2) when missing.
    Unknown fields are refused (400, naming the field). The same bodies travel over zenoh (api/zenoh.md).
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
paths:
  /v1/plan:
    post:
      summary: One planning cycle for the current state.
      description: Returns the command to hold for the next control period (`planner.dt`).
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/PlanRequest" }
      responses:
        "200":
          description: The chosen command, its score, the predicted rollout and the candidate counts.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/PlanReply" }
        "400": { $ref: "#/components/responses/Invalid" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "413": { $ref: "#/components/responses/TooLarge" }
        "408": { $ref: "#/components/responses/SlowBody" }
        "415": { $ref: "#/components/responses/NotJson" }
        "503": { $ref: "#/components/responses/Overloaded" }
        "504": { $ref: "#/components/responses/Timeout" }
  /v1/simulate:
    post:
      summary: A whole closed-loop flight.
      description: Plans every `planner.dt`, holds each command for that period through the vehicle's response model, and stops with an outcome.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/SimulateRequest" }
      responses:
        "200":
          description: The outcome, summary figures and every recorded step.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/SimulateReply" }
        "400": { $ref: "#/components/responses/Invalid" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "413": { $ref: "#/components/responses/TooLarge" }
        "408": { $ref: "#/components/responses/SlowBody" }
        "415": { $ref: "#/components/responses/NotJson" }
        "503": { $ref: "#/components/responses/Overloaded" }
        "504": { $ref: "#/components/responses/Timeout" }
  /v1/fleet:
    post:
      summary: Several vehicles flown side by side in one world, each avoiding the others.
      description: "Every vehicle plans every `dt` (one for the whole fleet) against the others' announced paths (the first period of each one's choice, then the braking path that made it admissible), one after the other in the request's order; the referee checks every pair exactly along both flown segments. A vehicle whose flight has ended (at its goal, say) brakes to rest along the path it last announced. Each vehicle is validated as a /v1/simulate request would be, its fields named under `vehicles.N`."
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/FleetRequest" }
      responses:
        "200":
          description: One flight per vehicle, in the request's order, and the closest approach between any two.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/FleetReply" }
        "400": { $ref: "#/components/responses/Invalid" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "413": { $ref: "#/components/responses/TooLarge" }
        "408": { $ref: "#/components/responses/SlowBody" }
        "415": { $ref: "#/components/responses/NotJson" }
        "503": { $ref: "#/components/responses/Overloaded" }
        "504": { $ref: "#/components/responses/Timeout" }
  /v1/scenarios:
    get:
      summary: The built-in scenarios (paper-like maps as /v1/simulate requests).
      responses:
        "200":
          description: Every built-in scenario.
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/Scenario" }
        "401": { $ref: "#/components/responses/Unauthorized" }
  /v1/objectives:
    get:
      summary: The objectives and their terms, with each term's name (its key in planner.weights and in scores) and default weight.
      responses:
        "200":
          description: Every objective kind, each with its terms in the order it adds them.
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/ObjectiveTerms" }
        "401": { $ref: "#/components/responses/Unauthorized" }
  /healthz:
    get:
      summary: Liveness and readiness; answers without touching the planning pool.
      security: [{}]
      responses:
        "200":
          description: Ready.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                additionalProperties: false
                properties:
                  status: { const: ok }
  /metrics:
    get:
      summary: Prometheus text exposition.
      description: hdwa_requests_total{route,status}, hdwa_plan_seconds (histogram per route, of the replies computed; refusals are not in it), hdwa_queue_wait_seconds{lane}, hdwa_in_flight{source}, hdwa_rejected_total{source}, hdwa_pool_workers, hdwa_map_cache_*. Open unless the service runs with `--metrics-need-token`.
      security: [{}, { bearer: [] }]
      responses:
        "200":
          description: Metrics.
          content:
            text/plain:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }
  /openapi.yaml:
    get:
      summary: This specification, as the running service was built with it.
      security: [{}]
      responses:
        "200":
          description: The OpenAPI document (YAML).
          content:
            application/yaml:
              schema: { type: object, required: [openapi, info, paths] }
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: Required on /v1/* when the service runs with `--token` (or HDWA_TOKEN).
  responses:
    Invalid:
      description: Bad JSON, a wrong type, a number out of range, an unknown mode or obstacle type, a degenerate or self-intersecting polygon, or a start or goal inside an obstacle. `field` names the field.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Unauthorized:
      description: A token is set and the request did not carry it.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    SlowBody:
      description: The body did not arrive within the read timeout (`hdwa serve --read-timeout`, 10 s by default; code `request_timeout`). A request head that does not arrive within it gets the connection closed.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    NotJson:
      description: The body was not sent as `Content-Type application/json` (code `unsupported_media_type`); nothing was planned.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    TooLarge:
      description: Over a cap of the service (body size, obstacle count, candidates per cycle, model steps per cycle, rollout table rows, rollout steps, response lags, speeds, simulated time).
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Overloaded:
      description: Every planning worker is busy; retry after the `Retry-After` seconds.
      headers:
        Retry-After:
          schema: { type: integer }
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
    Timeout:
      description: The request passed the service's deadline (`--deadline`); its work was stopped.
      content:
        application/json:
          schema: { $ref: "#/components/schemas/Error" }
  schemas:
    Number: { type: number }
    Metres:
      description: World position `[x north, y east]`, m.
      type: array
      items: { type: number, maximum: 1000000, minimum: -1000000 }
      minItems: 2
      maxItems: 2
    LatLon:
      type: object
      additionalProperties: false
      required: [lat, lon]
      description: "A position in WGS84 degrees, for a request with an `origin` (400 naming the position without one): converted exactly on the ellipsoid into the plane tangent at the origin, at the origin's height. At most 100 km from the origin (400 beyond)."
      properties:
        lat: { type: number, minimum: -90, maximum: 90 }
        lon: { type: number, minimum: -180, maximum: 180 }
    Point:
      description: "A position in a request: `[x north, y east]` in m, or `{lat, lon}` in degrees with the request's `origin`."
      oneOf:
        - { $ref: "#/components/schemas/Metres" }
        - { $ref: "#/components/schemas/LatLon" }
    Origin:
      type: object
      additionalProperties: false
      required: [lat, lon]
      description: "The local frame's zero on the WGS84 ellipsoid: x points north and y east in the plane tangent there. With it, any position of the request may be `{lat, lon}`, the world may hold `geojson`, and the reply gives `lat` and `lon` beside each position. Within 10 km the plane keeps distances from the origin to 4 mm (it lies 7.8 m above the ground there; docs/geography.md)."
      properties:
        lat: { type: number, minimum: -90, maximum: 90, description: "degrees north" }
        lon: { type: number, minimum: -180, maximum: 180, description: "degrees east" }
        alt: { type: number, default: 0, minimum: -1000000, maximum: 1000000, description: "Ellipsoidal height the service plans at, m: positions in degrees are taken at it." }
    Position:
      description: World position `[x north, y east]`, m, as flown (a flight may leave the range a request may give).
      type: array
      items: { type: number }
      minItems: 2
      maxItems: 2
    Velocity:
      description: Body velocity or command `[vx forward m/s, vy starboard m/s, omega turn rate rad/s]`.
      type: array
      items: { type: number, maximum: 1000000, minimum: -1000000 }
      minItems: 3
      maxItems: 3
    Vehicle:
      type: object
      additionalProperties: false
      description: Vehicle limits (paper Table 1) and response constants. Every field is optional.
      properties:
        preset: { enum: [quadrotor, helicopter, tiltrotor, vtol_fixed_wing], description: "Start from an airframe's defaults (docs/vehicle.md, \"Presets\"); every field given overrides them; a quadrotor's per-axis limits follow a speed_max (or else a vx_max) given with it. Without transition_speed, a vx_max below 15 m/s lowers the transition speed to it." }
        vx_max: { type: number, exclusiveMinimum: 0, maximum: 1000, default: 30, description: "Maximum forward speed, m/s." }
        vx_min: { type: number, maximum: 0, default: 0, description: "Minimum forward speed, m/s; must be <= 0 (the safety check needs a vehicle that can stop)." }
        vy_max: { type: number, minimum: 0, maximum: 1000, default: 5, description: "Maximum lateral speed, m/s." }
        speed_max: { type: number, exclusiveMinimum: 0, maximum: 1000, description: "Horizontal speed limit as a norm, m/s: sqrt(vx^2 + vy^2) stays at or below it, commanded and flown (a multicopter autopilot's horizontal velocity limit). Given, it caps the per-axis limits (vx_max, vy_max, -vx_min, transition_speed) left to the defaults or the preset. Not with model state_space. Left out: the per-axis limits alone (the quadrotor preset has 15)." }
        ax_max: { type: number, exclusiveMinimum: 0, default: 4, description: "Maximum forward acceleration, m/s^2.", maximum: 1000000 }
        ay_max: { type: number, exclusiveMinimum: 0, default: 4, description: "Maximum lateral acceleration, m/s^2.", maximum: 1000000 }
        omega_max: { type: number, exclusiveMinimum: 0, default: 0.3490658503988659, description: "Maximum turn rate, rad/s (20 deg/s).", maximum: 1000000 }
        omega_dot_max: { type: number, exclusiveMinimum: 0, default: 1.0471975511965976, description: "Maximum turn acceleration, rad/s^2 (60 deg/s^2).", maximum: 1000000 }
        bank_max: { type: number, exclusiveMinimum: 0, exclusiveMaximum: 1.5707963267948966, default: 0.3490658503988659, description: "Maximum bank angle, rad (20 deg); caps the turn rate above the transition speed: g tan(bank_max) / vx." }
        transition_speed: { type: number, minimum: 0, default: 15, description: "Speed above which the vehicle flies like an aircraft (coordinated turns, no lateral speed), m/s (about 29 kt).", maximum: 1000000 }
        radius: { type: number, exclusiveMinimum: 0, default: 1.5, description: "Footprint radius, m; clearances are measured from this circle. Not used with `footprint`.", maximum: 1000000 }
        footprint:
          type: array
          minItems: 3
          maxItems: 64
          items: { type: array, items: { type: number, maximum: 1000000, minimum: -1000000 }, minItems: 2, maxItems: 2 }
          description: "The footprint as a polygon instead of the circle of `radius`: vertices `[x forward, y starboard]`, m, in the body frame, in order (either sense); a simple polygon (convex or not, no edge crossing another) that holds the body origin (the point `position` gives). 400 naming vehicle.footprint otherwise; 413 past 64 vertices. Far from obstacles the planner measures the disc about the origin through the farthest vertex, near contact the polygon itself, exactly; the simulator judges contact from the polygon, and reports clearances from it (exact while that disc is within its own radius of an obstacle; farther out, the disc's). Moving obstacles and a fleet's other vehicles still see that disc, and where this spec speaks of footprint radii (margin's cap, clearance_scale's default, closest_approach) an outline's is that disc's. Left out: the circle of `radius`."
        tau_x: { type: number, exclusiveMinimum: 0, maximum: 60, default: 1.0, description: "Forward-speed response time constant, s." }
        tau_y: { type: number, exclusiveMinimum: 0, maximum: 60, default: 2.0, description: "Lateral-speed response time constant, s." }
        tau_omega: { type: number, exclusiveMinimum: 0, maximum: 60, default: 0.5, description: "Turn-rate response time constant, s." }
        model: { enum: [lags, state_space], default: lags, description: "The response model (docs/vehicle.md, 'The state-space model'). lags (default): a rate-limited first-order lag per channel (tau_x, tau_y, tau_omega). state_space: the paper's lateral-directional model (Eq. 1 at hover, Eq. 3 in forward flight) with a Yamaha R-MAX's hover derivatives, closed by TRC and yaw-rate loops below transition_speed and bank-to-turn with turn coordination above it; tau_y and tau_omega set its loop time constants, and its bank and roll rate are carried by the simulator but not on the wire (a state from the wire starts at trim). Each candidate then steps the whole model: a hybrid cycle costs several times as much. Left out of replies when lags." }
        margin: { type: number, minimum: 0, default: 0, maximum: 1000000, description: "Keep-out distance beyond the footprint, m (at most ten footprint radii; 413 past it): the planner keeps at least this much clearance (its braking check proves the footprint widened by it clear), like nav2's inflation radius but hard. Clearances are still reported from the footprint; a state inside the margin is planned out of it, not refused." }
        sensor:
          type: object
          additionalProperties: false
          required: [fov, range, rays]
          description: "A planar range sensor (a lidar) at the vehicle's centre, looking along its heading. In /v1/simulate the planner then knows only what the sensor has seen so far (its returns, and the bounds); contact is judged against the true map, and the reply's `seen` lists the returns. Ignored by /v1/plan (the request's map is what is known); refused in /v1/fleet."
          properties:
            fov: { type: number, exclusiveMinimum: 0, maximum: 6.283185307179587, description: "Field of view, rad, centred on the heading." }
            range: { type: number, exclusiveMinimum: 0, maximum: 1000000, description: "Farthest return, m." }
            rays: { type: integer, minimum: 1, maximum: 10000, description: "Rays spread evenly over the field of view." }
    Weights:
      type: object
      description: "Term weights of J = sum weight * term (paper Eq. 8, Table 2), keyed by term name. The names and their default weights are the ones GET /v1/objectives lists (a name serves every objective that has a term of that name); a term left out takes its default, and a name no objective has is refused (400, field planner.weights.<name>, the message listing the known names)."
      additionalProperties: { type: number, minimum: 0, maximum: 1000000 }
    Planner:
      type: object
      additionalProperties: false
      description: "Planner settings (paper Table 2 and our readings of it). Every field is optional. Left out, speed_resolution, turn_rate_resolution and clearance_scale follow the vehicle (docs/planner.md, 'Defaults that follow the vehicle'); for the default vehicle they are Table 2's values given here as defaults."
      properties:
        mode: { enum: [holonomic, nonholonomic, hybrid], default: hybrid, description: "Search space: holonomic (vx <= transition_speed, vy free, omega 0), nonholonomic (vy 0), hybrid (both regions)." }
        speed_resolution: { type: number, exclusiveMinimum: 0, default: 1, description: "Grid step of vx and vy, m/s. Left out: the coarsest of vx_max/30, min(transition_speed, vx_max)/15 and vy_max/5.", maximum: 1000000 }
        turn_rate_resolution: { type: number, exclusiveMinimum: 0, default: 0.017453292519943295, description: "Grid step of omega, rad/s. Left out: omega_max/20 (1 deg/s for the default vehicle).", maximum: 1000000 }
        weights: { $ref: "#/components/schemas/Weights" }
        horizon: { type: number, exclusiveMinimum: 0, maximum: 60, default: 5, description: "Prediction horizon, s (at most 60 s and 200 steps of dt)." }
        dt: { type: number, minimum: 0.01, maximum: 1, default: 0.2, description: "Sampling time: rollout step and control period, s (0.01 s to 1 s, at most horizon)." }
        obstacle_influence: { type: number, exclusiveMinimum: 0, default: 30, description: "R_max of Eq. 11, m: the paper objective's clearance scale.", maximum: 1000000 }
        clearance_scale: { type: number, exclusiveMinimum: 0, default: 4, description: "Clearance scale of the progress and navigation objectives, m. Left out: 8/3 of the footprint radius. The navigation objective asks for no more than the room its shortest path leaves over the next horizon, and for at least one footprint radius.", maximum: 1000000 }
        objective: { enum: [navigation, progress, paper], default: navigation, description: "navigation (default): guided by the shortest obstacle-free path to the goal (a navigation function, as in global DWA): heading along it, estimated time of arrival from each rollout's end, clearance discounted by what the vehicle can still escape, and hysteresis. progress: straight-line guidance (heading with arrival, signed progress, clearance over clearance_scale, hysteresis). paper: Eq. 8-11 as written." }
        window: { enum: [horizon, control_period], default: horizon, description: "Dynamic-window half-width a_max * horizon (the paper's Eq. 6) or a_max * dt (Fox et al.)." }
        envelope: { enum: [coordinated, paper], default: coordinated, description: "Turn limit above the transition speed: g tan(bank_max)/vx, or the paper's literal g tan(bank_max)/vx_max." }
        search: { enum: [coarse_to_fine, exhaustive], default: coarse_to_fine, description: "How the candidate grid is searched (docs/planner.md, 'The search'). coarse_to_fine (default): every command with vy = 0 or omega = 0 (the non-holonomic and holonomic subsets, whole), the hybrid's commands that combine both at every 5th turn rate and every 3rd lateral speed (and the extremes), then the unevaluated grid neighbours of the best admissible ones, round by round. exhaustive: every candidate, as the paper's DWA. Only the hybrid has commands that combine both; the other modes are searched whole either way." }
    Circle:
      type: object
      additionalProperties: false
      required: [type, center, radius]
      properties:
        type: { const: circle }
        center: { $ref: "#/components/schemas/Point" }
        radius: { type: number, exclusiveMinimum: 0, description: "m", maximum: 1000000 }
        velocity: { $ref: "#/components/schemas/ObstacleVelocity" }
    Rectangle:
      type: object
      additionalProperties: false
      required: [type, center, size]
      properties:
        type: { const: rectangle }
        center: { $ref: "#/components/schemas/Point" }
        size: { description: "[length along x, width along y] before rotation, m.", type: array, items: { type: number, exclusiveMinimum: 0, maximum: 1000000 }, minItems: 2, maxItems: 2 }
        rotation: { type: number, default: 0, description: "rad, clockwise like heading.", maximum: 1000000, minimum: -1000000 }
        velocity: { $ref: "#/components/schemas/ObstacleVelocity" }
    Polygon:
      type: object
      additionalProperties: false
      required: [type, vertices]
      properties:
        type: { const: polygon }
        vertices: { description: "A simple polygon (not self-intersecting), convex or concave; 3 to 512 vertices, holes included.", type: array, items: { $ref: "#/components/schemas/Point" }, minItems: 3 }
        holes: { description: "Free space inside the polygon: simple polygons inside it, apart from it and from each other (400 naming the hole otherwise).", type: array, items: { type: array, items: { $ref: "#/components/schemas/Point" }, minItems: 3 } }
        velocity: { $ref: "#/components/schemas/ObstacleVelocity" }
    OccupancyGrid:
      type: object
      additionalProperties: false
      required: [type, origin, resolution, width, height, data]
      description: "nav_msgs/OccupancyGrid's layout in the world frame. Cell (i, j) covers x in [origin.x + i resolution, origin.x + (i + 1) resolution] and y in [origin.y + j resolution, origin.y + (j + 1) resolution] (i along x, north; j along y, east); its value is data[j * width + i]: 0-100 occupancy, -1 unknown. Every occupied cell is an exact square obstacle. At most 4,000,000 cells over all grids of a request (configurable; 413 past it). With world.bounds, the grid must lie inside them. Cannot move."
      properties:
        type: { const: occupancy_grid }
        origin: { $ref: "#/components/schemas/Point" }
        resolution: { type: number, exclusiveMinimum: 0, maximum: 1000000, description: "Cell side, m." }
        width: { type: integer, minimum: 1, maximum: 4000000, description: "Cells along x." }
        height: { type: integer, minimum: 1, maximum: 4000000, description: "Cells along y." }
        data:
          description: "width * height cells: the base64 (RFC 4648) of the int8 bytes (two's complement: -1 is 0xFF), or a JSON array of ints. Replies and stored contexts write base64."
          oneOf:
            - { type: string, pattern: "^[A-Za-z0-9+/]*={0,2}$" }
            - { type: array, items: { type: integer, minimum: -1, maximum: 100 } }
        occupied_threshold: { type: integer, minimum: 0, maximum: 100, default: 65, description: "A cell at or above this value is occupied (map_server's 0.65)." }
        unknown: { enum: [free, obstacle], default: free, description: "What an unknown cell (-1) is." }
    Scan:
      type: object
      additionalProperties: false
      required: [type, origin, angle_min, angle_increment, ranges, range_max]
      description: "A range scan, sensor_msgs/LaserScan's fields (MAVLink OBSTACLE_DISTANCE maps onto it): ray k points at heading + angle_min + k angle_increment, measured like heading (clockwise from north). Each range in [range_min, range_max) is a return, a point obstacle; null, or a range outside that interval, is no return. At most 10,000 rays over all scans of a request (configurable; 413 past it). Cannot move."
      properties:
        type: { const: scan }
        origin: { $ref: "#/components/schemas/Point" }
        heading: { type: number, default: 0, description: "The sensor's heading, rad from north, clockwise.", maximum: 1000000, minimum: -1000000 }
        angle_min: { type: number, description: "rad, from the sensor's heading, clockwise.", maximum: 1000000, minimum: -1000000 }
        angle_increment: { type: number, description: "rad between rays.", maximum: 1000000, minimum: -1000000 }
        ranges: { type: array, items: { oneOf: [{ type: number, maximum: 1000000, minimum: -1000000 }, { type: "null" }] }, description: "m; null is no return." }
        range_min: { type: number, minimum: 0, default: 0, maximum: 1000000, description: "m" }
        range_max: { type: number, exclusiveMinimum: 0, maximum: 1000000, description: "m, above range_min." }
    Points:
      type: object
      additionalProperties: false
      required: [type, points]
      description: "Zero-size obstacles (a point cloud projected to the plane); the footprint keeps the clearance. At most 100,000 points over all point sets of a request (configurable; 413 past it). Cannot move."
      properties:
        type: { const: points }
        points: { type: array, items: { $ref: "#/components/schemas/Point" } }
    ObstacleVelocity:
      description: "A moving obstacle's velocity `[north, east]`, m/s, world frame, at most 200 m/s: the shape moves at it from t = 0 (a plan request's state, the start of a simulated flight). Left out: the obstacle stands still. At most max_moving_obstacles (32 by default) per request; refused on the zenoh stream, whose contexts outlive the request's clock."
      type: array
      items: { type: number, minimum: -200, maximum: 200 }
      minItems: 2
      maxItems: 2
    Obstacle:
      oneOf:
        - { $ref: "#/components/schemas/Circle" }
        - { $ref: "#/components/schemas/Rectangle" }
        - { $ref: "#/components/schemas/Polygon" }
        - { $ref: "#/components/schemas/OccupancyGrid" }
        - { $ref: "#/components/schemas/Scan" }
        - { $ref: "#/components/schemas/Points" }
      discriminator:
        propertyName: type
        mapping: { circle: "#/components/schemas/Circle", rectangle: "#/components/schemas/Rectangle", polygon: "#/components/schemas/Polygon", occupancy_grid: "#/components/schemas/OccupancyGrid", scan: "#/components/schemas/Scan", points: "#/components/schemas/Points" }
    Bounds:
      type: object
      additionalProperties: false
      required: [min, max]
      description: Map bounds; a fence the footprint must stay inside.
      properties:
        min: { $ref: "#/components/schemas/Point" }
        max: { $ref: "#/components/schemas/Point" }
    World:
      type: object
      additionalProperties: false
      properties:
        obstacles: { type: array, items: { $ref: "#/components/schemas/Obstacle" }, default: [], description: "At most 5000 (configurable); a grid, a scan or a point set counts as one." }
        bounds: { $ref: "#/components/schemas/Bounds" }
        geojson:
          type: object
          description: "No-fly zones and a fly-inside fence as an RFC 7946 FeatureCollection, Feature or geometry ([longitude, latitude] positions; needs `origin`). A Polygon or MultiPolygon is a zone (its holes free); a Point with properties.radius (m) a circular zone; a Polygon with properties.kind \"inclusion\" the fence the vehicle stays inside, laid down as an obstacle covering the box around it with the fence as its hole (the bounds become that box if none are given; one fence per world). The zones join `obstacles` after the ones given there. A ring that is not closed, crosses itself or its polygon's other rings, or a position out of range is 400 naming its path (world.geojson.features.2.geometry.coordinates.0)."
    State:
      type: object
      additionalProperties: false
      required: [position]
      properties:
        position: { $ref: "#/components/schemas/Point" }
        heading: { type: number, default: 0, description: "rad from north, clockwise.", maximum: 1000000, minimum: -1000000 }
        velocity: { $ref: "#/components/schemas/Velocity" }
        velocity_ned: { type: array, items: { type: number }, minItems: 3, maxItems: 3, description: "The velocity in the world frame instead of the body frame: [north, east, omega] (m/s, m/s, rad/s), as LOCAL_POSITION_NED and ATTITUDE report it; turned into the body frame by heading. Give velocity or velocity_ned, not both (400 naming the state)." }
    Goal:
      type: object
      additionalProperties: false
      required: [position]
      properties:
        position: { $ref: "#/components/schemas/Point" }
        radius: { type: number, exclusiveMinimum: 0, default: 5, description: "Reached within this distance, m (R_t).", maximum: 1000000 }
    PlanRequest:
      type: object
      additionalProperties: false
      required: [world, state]
      anyOf: [{ required: [goal] }, { required: [route] }]
      properties:
        origin: { $ref: "#/components/schemas/Origin" }
        vehicle: { $ref: "#/components/schemas/Vehicle" }
        planner: { $ref: "#/components/schemas/Planner" }
        world: { $ref: "#/components/schemas/World" }
        state: { $ref: "#/components/schemas/State" }
        goal: { $ref: "#/components/schemas/Goal" }
        route: { type: array, minItems: 1, maxItems: 256, items: { $ref: "#/components/schemas/Goal" }, description: "Waypoints flown through in order instead of one goal (give one or the other; with a route, goal, if given, must be its last waypoint): the vehicle passes each within its radius without stopping (the planner knows the next waypoint and measures on past it along that waypoint's own shortest path) and is reached at the last. 400 naming route.K for a waypoint outside the bounds or inside an obstacle." }
        evaluation: { type: boolean, default: false, description: "Also return every evaluated candidate with its terms (the evaluation map; with the default coarse-to-fine search, the candidates it reached)." }
        stamp: { type: number, minimum: 0, maximum: 1.0e11, description: "When the state was measured, seconds since the Unix epoch (UTC); echoed in the reply." }
        deadline: { type: number, minimum: 0.01, maximum: 60, description: "Longest wait for a planning thread, s (0.01 s, the shortest dt, to the service's deadline, 60 s by default): a plan that cannot start within it is answered 504 timeout naming `deadline`. Left out: three control periods (3 * planner.dt). Plans run on threads of their own, never behind simulations or fleets." }
    SimulateRequest:
      type: object
      additionalProperties: false
      required: [world, start]
      anyOf: [{ required: [goal] }, { required: [route] }]
      properties:
        origin: { $ref: "#/components/schemas/Origin" }
        vehicle: { $ref: "#/components/schemas/Vehicle" }
        planner: { $ref: "#/components/schemas/Planner" }
        world: { $ref: "#/components/schemas/World" }
        start: { $ref: "#/components/schemas/State" }
        goal: { $ref: "#/components/schemas/Goal" }
        route: { type: array, minItems: 1, maxItems: 256, items: { $ref: "#/components/schemas/Goal" }, description: "Waypoints flown through in order instead of one goal (give one or the other; with a route, goal, if given, must be its last waypoint): the vehicle passes each within its radius without stopping (the planner knows the next waypoint and measures on past it along that waypoint's own shortest path) and is reached at the last. 400 naming route.K for a waypoint outside the bounds or inside an obstacle." }
        max_time: { type: number, exclusiveMinimum: 0, default: 300, description: "Simulated-time budget, s (at most 1200 by default, configurable).", maximum: 1200 }
    Score:
      type: object
      description: "Term values in [0, 1] by term name, the objective's terms as GET /v1/objectives lists them (distance is in every objective), and their weighted `total`."
      required: [distance, total]
      additionalProperties: { type: number }
    PredictedPoint:
      type: object
      additionalProperties: false
      required: [t, position, heading, velocity]
      properties:
        t: { type: number, description: "s from now" }
        position: { $ref: "#/components/schemas/Position" }
        lat: { type: number, description: "degrees, with the request's origin" }
        lon: { type: number, description: "degrees, with the request's origin" }
        heading: { type: number }
        velocity: { $ref: "#/components/schemas/Velocity" }
    EvaluationEntry:
      type: object
      required: [command, admissible, straightened, deferred, distance, total]
      properties:
        command: { $ref: "#/components/schemas/Velocity" }
        admissible: { type: boolean, description: "Its first control period clear, its rollout clear until it ends (the navigation objective cuts a rollout short before a later contact; the others drop it), and able to brake to rest after one control period." }
        straightened: { type: boolean, description: "The rollout holds the command for a while and then straightens out (turn rate and, unless holonomic, lateral speed to zero); the default objective scores every command both ways, so each appears twice. false: held for the whole horizon." }
        deferred: { type: boolean, description: "Ranked behind every candidate that is not deferred, whatever its total. Two kinds: the hold at rest ([0, 0, 0] from a state at rest) where nothing moves, a fixed point of the closed loop (docs/decisions.md, \"A hold at rest is a fixed point\"); and, hybrid only, a side-step begun with no lateral speed under way that gives up forward speed (slows down, or, for a vehicle whose transition_speed is below vx_max, stays in TRC below the speed it could fly) without arriving sooner than the best forward command by the margin (docs/decisions.md, \"A side-step must arrive sooner\")." }
      additionalProperties: { type: number }
    PlanReply:
      type: object
      additionalProperties: false
      required: [command, status, score, predicted, candidates]
      properties:
        valid_until: { type: number, description: "Until when the command holds, s since the Unix epoch: planner.dt after the state it answers (its stamp, or when it was computed)." }
        waypoint: { type: integer, minimum: 0, description: "With a route: the index of the waypoint this command flies to, the first the state is not already within (a client flying a route over /v1/plan drops the waypoints before it from the next request)." }
        command: { $ref: "#/components/schemas/Velocity" }
        status: { enum: [ok, no_admissible_command, evading], description: "no_admissible_command: nothing could still stop safely (an unsafe state); the command is the candidate with a clear first period whose rollout keeps clear longest (the stop command where none has one and something moves). evading: no way to rest keeps off the moving obstacles' predicted paths (while braking and for the horizon after); the command flees them and can still come to rest clear of every still obstacle." }
        score: { $ref: "#/components/schemas/Score" }
        predicted: { type: array, items: { $ref: "#/components/schemas/PredictedPoint" }, description: "The chosen rollout, one point per dt." }
        candidates:
          type: object
          additionalProperties: false
          required: [evaluated, admissible]
          properties:
            evaluated: { type: integer, minimum: 0 }
            admissible: { type: integer, minimum: 0, description: "With evaluation: candidates that passed the braking check. Without: candidates whose first period and rollout are clear, as for evaluation's admissible (the braking check then runs in score order only until one passes)." }
        evaluation: { type: array, items: { $ref: "#/components/schemas/EvaluationEntry" } }
        stamp: { type: number, description: "The request's stamp, echoed: the state this command answers." }
        computed_at: { type: number, description: "When the service computed the plan, seconds since the Unix epoch (UTC)." }
        queued: { type: number, minimum: 0, description: "How long the request waited for a planning thread, s." }
    TrajectoryPoint:
      type: object
      additionalProperties: false
      required: [t, position, heading, velocity, command, clearance, score]
      properties:
        t: { type: number, description: "s" }
        position: { $ref: "#/components/schemas/Position" }
        lat: { type: number, description: "degrees, with the request's origin" }
        lon: { type: number, description: "degrees, with the request's origin" }
        heading: { type: number }
        velocity: { $ref: "#/components/schemas/Velocity" }
        command: { $ref: "#/components/schemas/Velocity", description: "Held from this step to the next." }
        clearance: { type: number, description: "Exact footprint clearance, m (at most 1e6)." }
        score:
          type: object
          required: [total]
          additionalProperties: { type: number }
    FleetRequest:
      type: object
      additionalProperties: false
      required: [world, vehicles]
      properties:
        origin: { $ref: "#/components/schemas/Origin" }
        world: { $ref: "#/components/schemas/World" }
        vehicles: { type: array, minItems: 1, maxItems: 16, items: { $ref: "#/components/schemas/FleetMember" }, description: "At most 16 (max_fleet). Starts may not overlap; every planner.dt must be the same." }
        max_time: { type: number, exclusiveMinimum: 0, default: 300, description: "Simulated-time budget, s, for every vehicle.", maximum: 1000000 }
    FleetMember:
      type: object
      additionalProperties: false
      required: [start]
      anyOf: [{ required: [goal] }, { required: [route] }]
      properties:
        vehicle: { $ref: "#/components/schemas/Vehicle" }
        planner: { $ref: "#/components/schemas/Planner" }
        start: { $ref: "#/components/schemas/State" }
        goal: { $ref: "#/components/schemas/Goal" }
        route: { type: array, minItems: 1, maxItems: 256, items: { $ref: "#/components/schemas/Goal" }, description: "Waypoints flown through in order instead of one goal (give one or the other; with a route, goal, if given, must be its last waypoint): the vehicle passes each within its radius without stopping (the planner knows the next waypoint and measures on past it along that waypoint's own shortest path) and is reached at the last. 400 naming route.K for a waypoint outside the bounds or inside an obstacle." }
    FleetReply:
      type: object
      additionalProperties: false
      required: [vehicles]
      properties:
        vehicles: { type: array, items: { $ref: "#/components/schemas/SimulateReply" } }
        closest_approach:
          type: object
          additionalProperties: false
          required: [distance, between, t]
          description: "The closest two footprints came (absent for a fleet of one)."
          properties:
            distance: { type: number, description: "Centre distance minus both footprint radii (an outline's: its farthest vertex), m (at most 1e6; 0 or below: they touched)." }
            between: { type: array, items: { type: integer, minimum: 0 }, minItems: 2, maxItems: 2, description: "Indices into vehicles." }
            t: { type: number, description: "s" }
    SimulateReply:
      type: object
      additionalProperties: false
      required: [outcome, time, path_length, min_clearance, trajectory, stats]
      properties:
        passed: { type: array, items: { type: number }, description: "With a route: when each waypoint was passed, s, in order; the last is `time` when the flight reached." }
        outcome: { enum: [reached, collided, struck, stalled, timeout, cancelled], description: "collided: the footprint touched a static obstacle or the bounds, or drove into a moving one. struck: a moving obstacle touched the footprint while the vehicle was at rest or moving away from it (nothing it could do kept it clear). stalled: no progress toward the target over the stall window (a local minimum)." }
        time: { type: number, description: "Time to target when reached, else time simulated, s." }
        path_length: { type: number, description: "m" }
        min_clearance: { type: number, description: "Smallest exact footprint clearance along the flown path, m (at most 1e6)." }
        trajectory: { type: array, items: { $ref: "#/components/schemas/TrajectoryPoint" } }
        seen:
          type: object
          additionalProperties: false
          required: [points, t]
          description: "With vehicle.sensor: the sensor's returns (one per cell of half the clearance field's spacing, of an eighth of it with vehicle.footprint), points[k] first seen at t[k] s."
          properties:
            points: { type: array, items: { $ref: "#/components/schemas/Position" } }
            t: { type: array, items: { type: number } }
        stats:
          type: object
          additionalProperties: false
          required: [steps, plan_time_us, mean_speed, max_speed, max_lateral_speed]
          properties:
            steps: { type: integer }
            plan_time_us:
              type: object
              additionalProperties: false
              required: [median, p99]
              properties:
                median: { type: integer }
                p99: { type: integer }
            mean_speed: { type: number }
            max_speed: { type: number }
            max_lateral_speed: { type: number }
    ObjectiveTerms:
      type: object
      additionalProperties: false
      required: [objective, terms]
      properties:
        objective: { enum: [navigation, progress, paper] }
        terms:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [name, weight]
            properties:
              name: { type: string, description: "The term's key in planner.weights and in score and evaluation entries." }
              weight: { type: number, minimum: 0, description: "Its weight when planner.weights leaves it out." }
    Scenario:
      type: object
      additionalProperties: false
      required: [name, request]
      properties:
        name: { type: string }
        description: { type: string }
        request: { $ref: "#/components/schemas/SimulateRequest" }
    Error:
      type: object
      additionalProperties: false
      required: [error]
      properties:
        error:
          type: object
          additionalProperties: false
          required: [code, message]
          properties:
            code: { enum: [invalid_request, request_timeout, too_large, unsupported_media_type, unauthorized, overloaded, timeout, not_found, method_not_allowed, internal] }
            message: { type: string }
            field: { type: string, description: "Dotted path of the field at fault, e.g. planner.dt or world.obstacles.3.radius." }
