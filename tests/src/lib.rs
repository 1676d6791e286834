//! Fixtures shared by the integration tests in `tests/tests/`: scripted robots that
//! implement the `ssrl-nostd` HAL traits without any physics.
