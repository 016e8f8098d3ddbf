//! Start-up failures of `fleetplan serve` name what failed.

use fleetplan::api::ServeConfig;

#[tokio::test]
async fn an_address_in_use_is_named_in_the_error() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap();
    let config = ServeConfig {
        addr,
        ..ServeConfig::for_tests()
    };
    let error = fleetplan::api::serve(config).await.unwrap_err();
    let message = format!("{error:#}");
    assert!(
        message.starts_with(&format!("cannot listen on {addr}: ")),
        "{message}"
    );
}
