//! `GET /api/robot/urdf`: the URDF the simulator loads, so the 3D view draws the same robot.

use axum::http::header;
use axum::response::IntoResponse;

#[utoipa::path(get, path = "/api/robot/urdf", responses((status = 200, content_type = "application/xml", body = String)))]
pub async fn urdf() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "application/xml"),
            (header::CACHE_CONTROL, "public, max-age=3600"),
        ],
        rtlplan_robot::PANDA_URDF,
    )
}
