//! The contract's error body: `{ "error": { "code", "message", "field" } }`.

use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ApiError {
    /// Machine-readable class: `invalid_request`, `too_large`, `overloaded`, `timeout`, `internal`.
    pub code: &'static str,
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
        ApiError { code: "invalid_request", message: message.into(), field: Some(field.into()) }
    }
    pub fn too_large(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError { code: "too_large", message: message.into(), field: Some(field.into()) }
    }
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        ApiError { code, message: message.into(), field: None }
    }
    /// The HTTP status this error maps to.
    pub fn status(&self) -> u16 {
        match self.code {
            "invalid_request" => 400,
            "request_timeout" => 408,
            "too_large" => 413,
            "unsupported_media_type" => 415,
            "unprocessable" => 422,
            "overloaded" => 503,
            "timeout" => 504,
            _ => 500,
        }
    }
    pub fn to_json(&self) -> String {
        serde_json::to_string(&ErrorBody { error: self }).expect("error body serialises")
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{}: {} ({})", field, self.message, self.code),
            None => write!(f, "{} ({})", self.message, self.code),
        }
    }
}

impl std::error::Error for ApiError {}

/// Parse a JSON body, naming the field at fault on failure.
pub fn parse<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = dotted(e.path());
        let inner = e.into_inner();
        let message = match inner.classify() {
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof => format!("the body is not valid JSON: {inner}"),
            _ => inner.to_string(),
        };
        let field = if field.is_empty() || field == "?" { None } else { Some(field) };
        let field = field.map(|f| obstacle_field(bytes, &f).unwrap_or(f));
        ApiError { code: "invalid_request", message, field }
    })
}

/// serde reads a tagged obstacle (`{"type": "circle", ...}`) as a whole, so its errors stop at
/// `world.obstacles.3`. Read that obstacle again against its possible fields to name the one at
/// fault (`world.obstacles.3.radius`).
fn obstacle_field(bytes: &[u8], field: &str) -> Option<String> {
    let index: usize = field.strip_prefix("world.obstacles.")?.parse().ok()?;
    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Fields {
        r#type: Option<String>,
        center: Option<[f64; 2]>,
        radius: Option<f64>,
        size: Option<[f64; 2]>,
        rotation: Option<f64>,
        vertices: Option<Vec<[f64; 2]>>,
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
