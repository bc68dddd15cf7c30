//! The contract's error body: `{ "error": { "code", "message", "field" } }`.

use serde::Serialize;

/// Every error class the service answers with, one HTTP status each. On the wire it is the
/// snake-case name (`"invalid_request"`), in the error body's `code`, on HTTP and zenoh alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Code {
    /// Malformed or out of range; `field` names the part at fault.
    InvalidRequest,
    /// The body, a head or a stamped state did not arrive in time.
    RequestTimeout,
    /// Over a cap of the service.
    TooLarge,
    /// The body is not JSON.
    UnsupportedMediaType,
    Unauthorized,
    NotFound,
    MethodNotAllowed,
    /// Every worker is busy (or the stream's store is full).
    Overloaded,
    /// The request took longer than the deadline.
    Timeout,
    /// A file of the command line could not be read or written.
    Io,
    Internal,
}

impl Code {
    /// The HTTP status this class maps to.
    pub fn status(self) -> u16 {
        match self {
            Code::InvalidRequest => 400,
            Code::Unauthorized => 401,
            Code::NotFound => 404,
            Code::MethodNotAllowed => 405,
            Code::RequestTimeout => 408,
            Code::TooLarge => 413,
            Code::UnsupportedMediaType => 415,
            Code::Overloaded => 503,
            Code::Timeout => 504,
            Code::Io | Code::Internal => 500,
        }
    }

    /// The wire name.
    pub fn name(self) -> &'static str {
        match self {
            Code::InvalidRequest => "invalid_request",
            Code::RequestTimeout => "request_timeout",
            Code::TooLarge => "too_large",
            Code::UnsupportedMediaType => "unsupported_media_type",
            Code::Unauthorized => "unauthorized",
            Code::NotFound => "not_found",
            Code::MethodNotAllowed => "method_not_allowed",
            Code::Overloaded => "overloaded",
            Code::Timeout => "timeout",
            Code::Io => "io",
            Code::Internal => "internal",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ApiError {
    pub code: Code,
    pub message: String,
    /// Dotted path of the field at fault (`planner.dt`, `world.obstacles.3.radius`), when one is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

#[derive(Serialize)]
pub struct ErrorBody<'a> {
    pub error: &'a ApiError,
}

impl ApiError {
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError { code: Code::InvalidRequest, message: message.into(), field: Some(field.into()) }
    }
    pub fn too_large(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError { code: Code::TooLarge, message: message.into(), field: Some(field.into()) }
    }
    pub fn new(code: Code, message: impl Into<String>) -> Self {
        ApiError { code, message: message.into(), field: None }
    }
    /// The HTTP status this error maps to.
    pub fn status(&self) -> u16 {
        self.code.status()
    }
    pub fn to_json(&self) -> String {
        serde_json::to_string(&ErrorBody { error: self }).expect("error body serialises")
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{}: {} ({})", field, self.message, self.code.name()),
            None => write!(f, "{} ({})", self.message, self.code.name()),
        }
    }
}

impl std::error::Error for ApiError {}

/// Parse a JSON body, naming the field at fault on failure.
pub fn parse<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    parse_about(bytes, None)
}

/// [`parse`] for a body whose positions in latitude and longitude may refer to `origin` when it
/// gives none of its own (the origin a stream context holds). Positions and GeoJSON are turned
/// into local metres first (`located`); a body that is not JSON is left to the typed read to name.
pub fn parse_about<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    origin: Option<crate::geo::Origin>,
) -> Result<T, ApiError> {
    let has = |key: &[u8]| bytes.windows(key.len()).any(|w| w == key);
    let (geography, route) = (super::located::mentions_geography(bytes), has(b"\"route\""));
    let vehicle = has(b"\"preset\"") || has(b"\"speed_max\"") || (has(b"\"vx_max\"") && !has(b"\"transition_speed\""));
    if (geography || route || vehicle)
        && let Ok(mut body) = serde_json::from_slice::<serde_json::Value>(bytes)
    {
        if geography {
            super::located::localize(&mut body, origin)?;
        }
        super::presets::fill_body(&mut body)?;
        let filled = super::types::goal_from_route(&mut body)?;
        return typed(&serde_json::to_vec(&body).expect("a JSON value serialises")).map_err(|mut e| {
            // A fault in a goal filled from a route is the route's last waypoint's.
            if let Some(f) = &e.field
                && let Some((goal, waypoint)) = filled.iter().find(|(g, _)| f == g || f.starts_with(&format!("{g}.")))
            {
                e.field = Some(f.replacen(goal.as_str(), waypoint, 1));
            }
            e
        });
    }
    typed(bytes)
}

fn typed<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = dotted(e.path());
        let inner = e.into_inner();
        let message = match inner.classify() {
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
                match serde_json::from_slice::<serde_json::Value>(bytes) {
                    // Valid JSON after all: serde reads an array longer than a fixed-length field (a
                    // position of three numbers) as trailing characters.
                    Ok(body) => match value_at(&body, &field) {
                        Some(serde_json::Value::Array(items)) => {
                            format!("has {} elements, more than this field takes", items.len())
                        }
                        _ => format!("does not have this field's form: {inner}"),
                    },
                    Err(_) => format!("the body is not valid JSON: {inner}"),
                }
            }
            _ => inner.to_string(),
        };
        let field = if field.is_empty() || field == "?" { None } else { Some(field) };
        let field = field.map(|f| obstacle_field(bytes, &f).unwrap_or(f));
        ApiError { code: Code::InvalidRequest, message, field }
    })
}

/// The value at a dotted field path (`state.position`, `world.obstacles.3.center`) of a body.
fn value_at<'a>(body: &'a serde_json::Value, field: &str) -> Option<&'a serde_json::Value> {
    field.split('.').try_fold(body, |v, key| match v {
        serde_json::Value::Array(items) => items.get(key.parse::<usize>().ok()?),
        _ => v.get(key),
    })
}

/// serde reads a tagged obstacle (`{"type": "circle", ...}`, with a `velocity` beside its shape) as
/// a whole, so its errors stop at `world.obstacles.3`. Read that obstacle again against its possible fields to name the one at
/// fault (`world.obstacles.3.radius`).
fn obstacle_field(bytes: &[u8], field: &str) -> Option<String> {
    let index: usize = field.strip_prefix("world.obstacles.")?.parse().ok()?;
    #[derive(serde::Deserialize)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        Circle,
        Rectangle,
        Polygon,
        OccupancyGrid,
        Scan,
        Points,
    }
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Fields {
        r#type: Option<Kind>,
        velocity: Option<[f64; 2]>,
        center: Option<[f64; 2]>,
        radius: Option<f64>,
        size: Option<[f64; 2]>,
        rotation: Option<f64>,
        vertices: Option<Vec<[f64; 2]>>,
        holes: Option<Vec<Vec<[f64; 2]>>>,
        origin: Option<[f64; 2]>,
        resolution: Option<f64>,
        width: Option<usize>,
        height: Option<usize>,
        data: Option<crate::world::GridData>,
        occupied_threshold: Option<i8>,
        unknown: Option<crate::world::Unknown>,
        heading: Option<f64>,
        angle_min: Option<f64>,
        angle_increment: Option<f64>,
        ranges: Option<Vec<Option<f64>>>,
        range_min: Option<f64>,
        range_max: Option<f64>,
        points: Option<Vec<[f64; 2]>>,
    }
    let doc: serde_json::Value = serde_json::from_slice(bytes).ok()?;
    let obstacle = doc.get("world")?.get("obstacles")?.get(index)?;
    match serde_path_to_error::deserialize::<_, Fields>(obstacle) {
        Err(e) if !dotted(e.path()).is_empty() => Some(format!("{field}.{}", dotted(e.path()))),
        _ => None,
    }
}

fn dotted(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let parts: Vec<String> = path
        .iter()
        .filter_map(|s| match s {
            Segment::Seq { index } => Some(index.to_string()),
            Segment::Map { key } => Some(key.clone()),
            Segment::Enum { variant } => Some(variant.clone()),
            Segment::Unknown => None,
        })
        .collect();
    parts.join(".")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_array_too_long_is_named_as_such_not_as_broken_json() {
        let body = br#"{"world": {"obstacles": []}, "state": {"position": [0, 0, 5], "velocity": [0, 0, 0]}, "goal": {"position": [100, 0]}}"#;
        let e = parse::<crate::api::types::PlanRequest>(body).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("state.position"));
        assert_eq!(e.message, "has 3 elements, more than this field takes");
        let e = parse::<crate::api::types::PlanRequest>(br#"{"world": {"obstacles": [}"#).unwrap_err();
        assert!(e.message.starts_with("the body is not valid JSON"), "{}", e.message);
    }
}
