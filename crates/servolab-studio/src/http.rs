//! The HTTP side: the routes, the guard every request passes (Host and Origin on the loopback
//! address only, against DNS rebinding and cross-site requests; the body size cap), the
//! superseded-request rule and the embedded page.
//!
//! Work is done one request at a time on a blocking thread. A request whose sequence number is
//! older than the newest one seen is answered `{"seq": n, "superseded": true}` without being
//! computed, both on arrival and when its turn comes, so a drag never queues stale work.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Serialize;
use tokio::sync::Semaphore;

use crate::api::{
    ApiError, Context, EvaluateRequest, FormRequest, GainRequest, MAX_BODY_BYTES, SaveRequest,
    parse,
};
use crate::session::Session;
use crate::state_space::{StartStateSpace, StateSpaceRequest, StateSpaceSaveRequest};

const INDEX_HTML: &str = include_str!("../assets/index.html");
const STUDIO_JS: &str = include_str!("../assets/studio.js");
const STUDIO_SS_JS: &str = include_str!("../assets/studio-ss.js");
const STUDIO_CSS: &str = include_str!("../assets/studio.css");

/// The server's shared state.
pub(crate) struct AppState {
    pub(crate) context: Context,
    pub(crate) session: Session,
    /// The port, for the Host and Origin checks.
    pub(crate) port: u16,
    /// The newest evaluation sequence number seen.
    newest: AtomicU64,
    /// One computation at a time.
    work: Semaphore,
}

impl AppState {
    pub(crate) fn new(session: Session, port: u16) -> Self {
        AppState {
            context: Context {
                plant: session.plant.clone(),
                rig: session.rig.clone(),
                state_space: session.state_space.plant.clone(),
            },
            session,
            port,
            newest: AtomicU64::new(0),
            work: Semaphore::new(1),
        }
    }
}

/// The routes, behind the guard.
pub(crate) fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/", get(index))
        .route(
            "/studio.js",
            get(|| async { asset(STUDIO_JS, "text/javascript") }),
        )
        .route(
            "/studio-ss.js",
            get(|| async { asset(STUDIO_SS_JS, "text/javascript") }),
        )
        .route(
            "/studio.css",
            get(|| async { asset(STUDIO_CSS, "text/css") }),
        )
        .route("/api/start", get(start))
        .route("/api/evaluate", post(evaluate))
        .route("/api/gain", post(gain))
        .route("/api/form", post(form))
        .route("/api/save", post(save))
        .route("/api/ss/evaluate", post(evaluate_state_space))
        .route("/api/ss/save", post(save_state_space))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page: open /") })
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state)
}

/// A JSON answer.
fn json(status: StatusCode, value: &impl Serialize) -> Response {
    match serde_json::to_string(value) {
        Ok(body) => (status, [(header::CONTENT_TYPE, "application/json")], body).into_response(),
        Err(e) => error(
            StatusCode::UNPROCESSABLE_ENTITY,
            &format!("cannot encode: {e}"),
        ),
    }
}

/// `{"error": message}` with `status`.
fn error(status: StatusCode, message: &str) -> Response {
    let body = serde_json::json!({ "error": message }).to_string();
    (status, [(header::CONTENT_TYPE, "application/json")], body).into_response()
}

fn api_error(e: ApiError) -> Response {
    let status = StatusCode::from_u16(e.status).unwrap_or(StatusCode::BAD_REQUEST);
    error(status, &e.error)
}

fn asset(body: &'static str, kind: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

async fn index() -> Response {
    let mut response = asset(INDEX_HTML, "text/html; charset=utf-8");
    // Nothing from outside: the page, its script and its style come from this server only.
    response.headers_mut().insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
             connect-src 'self'; img-src 'self' data:",
        ),
    );
    response
}

/// Whether `value` is this server's own loopback address (`127.0.0.1:PORT` or `localhost:PORT`),
/// with `scheme` before it for an Origin.
fn is_own(value: &str, scheme: &str, port: u16) -> bool {
    let Some(rest) = value.strip_prefix(scheme) else {
        return false;
    };
    rest == format!("127.0.0.1:{port}") || rest == format!("localhost:{port}")
}

/// Refuses requests not addressed to this server by its loopback name (a foreign Host is a DNS
/// rebinding attempt, a foreign Origin a cross-site request).
async fn guard(State(state): State<Arc<AppState>>, request: Request, next: Next) -> Response {
    let headers: &HeaderMap = request.headers();
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    if !host.is_some_and(|h| is_own(h, "", state.port)) {
        return error(
            StatusCode::FORBIDDEN,
            &format!(
                "the studio answers only requests to http://127.0.0.1:{0}/ or http://localhost:{0}/",
                state.port
            ),
        );
    }
    if let Some(origin) = headers.get(header::ORIGIN) {
        let own = origin
            .to_str()
            .is_ok_and(|o| is_own(o, "http://", state.port));
        if !own {
            return error(
                StatusCode::FORBIDDEN,
                "requests from another site are refused: use the studio's own page",
            );
        }
    }
    next.run(request).await
}

#[derive(Serialize)]
struct Start<'a> {
    plant: String,
    plant_source: &'a str,
    sample_time_s: f64,
    designs: &'a [crate::session::StartDesign],
    forms: Vec<(&'static str, &'static str)>,
    target: (f64, f64),
    state_space: StateSpaceStartJson<'a>,
}

/// Part II's starting point as the page reads it.
#[derive(Serialize)]
struct StateSpaceStartJson<'a> {
    /// Why there is no design model (`None`: there is one).
    unavailable: Option<&'a str>,
    plant_words: &'a str,
    state_names: &'a [String],
    designs: &'a [StartStateSpace],
    kalman_noise: servolab::statespace::riccati::KalmanNoise,
}

async fn start(State(state): State<Arc<AppState>>) -> Response {
    let s = &state.session;
    let forms = servolab::controller::ControllerKind::ALL
        .iter()
        .map(|k| (k.name(), k.formula()))
        .collect();
    let ss = &s.state_space;
    json(
        StatusCode::OK,
        &Start {
            plant: s.plant.to_string(),
            plant_source: &s.plant_source,
            sample_time_s: s.plant.sample_time_s(),
            designs: &s.designs,
            forms,
            target: s.target,
            state_space: StateSpaceStartJson {
                unavailable: ss.plant.as_ref().err().map(String::as_str),
                plant_words: &ss.plant_words,
                state_names: ss.plant.as_ref().map_or(&[], |p| &p.state_names),
                designs: &ss.designs,
                kalman_noise: crate::state_space::default_kalman_noise(),
            },
        },
    )
}

/// Runs `work` on a blocking thread, one at a time.
async fn compute<T: Send + 'static>(
    state: &Arc<AppState>,
    work: impl FnOnce(&AppState) -> T + Send + 'static,
) -> Option<T> {
    let _permit = state.work.acquire().await.ok()?;
    let state = state.clone();
    tokio::task::spawn_blocking(move || work(&state)).await.ok()
}

fn superseded(seq: u64) -> Response {
    json(
        StatusCode::OK,
        &serde_json::json!({ "seq": seq, "superseded": true }),
    )
}

async fn evaluate(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    let request: EvaluateRequest = match parse(&body) {
        Ok(r) => r,
        Err(e) => return api_error(e),
    };
    latest(state, request.seq, move |s| s.context.evaluate(&request)).await
}

async fn evaluate_state_space(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    let request: StateSpaceRequest = match parse(&body) {
        Ok(r) => r,
        Err(e) => return api_error(e),
    };
    latest(state, request.seq, move |s| {
        s.context.evaluate_state_space(&request)
    })
    .await
}

/// Answers request `seq` with `work` unless a newer one was seen (module doc).
async fn latest<T: Serialize + Send + 'static>(
    state: Arc<AppState>,
    seq: u64,
    work: impl FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
) -> Response {
    if state.newest.fetch_max(seq, Ordering::SeqCst) > seq {
        return superseded(seq);
    }
    let answer = compute(&state, move |s| {
        if s.newest.load(Ordering::SeqCst) > seq {
            return None;
        }
        Some(work(s))
    })
    .await;
    match answer {
        Some(Some(Ok(e))) => json(StatusCode::OK, &e),
        Some(Some(Err(e))) => api_error(e),
        Some(None) => superseded(seq),
        None => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the evaluation failed (a bug)",
        ),
    }
}

/// Parses `body` and answers it with `work` on the blocking thread.
async fn answer<R, T>(
    state: Arc<AppState>,
    body: Bytes,
    work: fn(&AppState, &R) -> Result<T, ApiError>,
) -> Response
where
    R: serde::de::DeserializeOwned + Send + 'static,
    T: Serialize + Send + 'static,
{
    let request: R = match parse(&body) {
        Ok(r) => r,
        Err(e) => return api_error(e),
    };
    match compute(&state, move |s| work(s, &request)).await {
        Some(Ok(v)) => json(StatusCode::OK, &v),
        Some(Err(e)) => api_error(e),
        None => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the request failed (a bug)",
        ),
    }
}

async fn gain(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    answer::<GainRequest, _>(state, body, |s, r| s.context.gain(r)).await
}

async fn form(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    answer::<FormRequest, _>(state, body, |s, r| s.context.form(r)).await
}

async fn save(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    answer::<SaveRequest, _>(state, body, |s, r| {
        s.context
            .save(r, &s.session.designs, |p| s.session.is_input(p))
    })
    .await
}

async fn save_state_space(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    answer::<StateSpaceSaveRequest, _>(state, body, |s, r| {
        s.context.save_state_space(r, |p| s.session.is_input(p))
    })
    .await
}
