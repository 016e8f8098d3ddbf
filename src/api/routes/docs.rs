//! The OpenAPI document and the Swagger UI, whose assets are vendored into the binary
//! (assets/swagger-ui, swagger-ui-dist 5): nothing is fetched from the network.

use axum::http::header;
use axum::response::{Html, IntoResponse};

use crate::api::openapi::openapi_json;

const SWAGGER_BUNDLE: &[u8] = include_bytes!("../../../assets/swagger-ui/swagger-ui-bundle.js");
const SWAGGER_CSS: &[u8] = include_bytes!("../../../assets/swagger-ui/swagger-ui.css");

const INDEX: &str = r##"<!doctype html>
<html lang="en">
<head>
  <meta charset="utf-8">
  <title>fleetplan API</title>
  <link rel="stylesheet" href="/docs/swagger-ui.css">
</head>
<body>
  <div id="swagger-ui"></div>
  <script src="/docs/swagger-ui-bundle.js"></script>
  <script>
    window.onload = () => { window.ui = SwaggerUIBundle({ url: "/openapi.json", dom_id: "#swagger-ui" }); };
  </script>
</body>
</html>
"##;

/// The OpenAPI document of this service.
pub async fn openapi() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/json")], openapi_json())
}

/// The Swagger UI page.
pub async fn index() -> Html<&'static str> {
    Html(INDEX)
}

pub async fn bundle() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/javascript")], SWAGGER_BUNDLE)
}

pub async fn stylesheet() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/css")], SWAGGER_CSS)
}
