//! The OpenAPI document served at `/api/openapi.json`, generated from the handlers.

use utoipa::OpenApi;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "rtlplan",
        description = "Reactive temporal-logic planning and control of a simulated Franka Panda. WebSocket protocol: docs/protocol.md."
    ),
    paths(
        crate::routes::health::health,
        crate::routes::health::metrics,
        crate::routes::robot::urdf,
        crate::routes::scenarios::list,
        crate::routes::scenarios::get,
        crate::routes::specs::check_spec,
        crate::routes::automata::from_hoa,
        crate::routes::session::get,
        crate::routes::session::load,
        crate::routes::session::command,
        crate::routes::session::counter_strategy,
        crate::routes::runs::submit,
        crate::routes::runs::list,
        crate::routes::runs::get,
        crate::routes::runs::trace,
        crate::routes::runs::delete,
        crate::routes::sweeps::submit,
        crate::routes::sweeps::list,
        crate::routes::sweeps::get,
        crate::routes::sweeps::runs,
        crate::routes::sweeps::delete,
        crate::routes::teach::get,
        crate::routes::teach::mode,
        crate::routes::teach::tool,
        crate::routes::teach::start,
        crate::routes::teach::stop,
        crate::routes::teach::get_demo,
        crate::routes::teach::delete_demo,
        crate::routes::teach::learn,
        crate::routes::teach::job,
        crate::routes::teach::bind,
    ),
    components(schemas(
        crate::error::ErrorBody,
        crate::wire::Command,
        crate::batch::EventSpec,
        crate::batch::Events,
        crate::sweeps::SweepProgress,
        crate::sweeps::SweepStatus
    ))
)]
pub struct ApiDoc;
