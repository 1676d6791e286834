//! The arena's one error: a world that cannot be simulated.

/// Why an arena, a body or a lifetime's lights were refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ArenaError {
    /// A bad arena.
    InvalidGeometry(&'static str),
    /// Bad light values.
    InvalidRewards(String),
    /// A bad body.
    InvalidBody(&'static str),
    /// An obstacle layout that leaves the robot no free place (the obstacle world).
    InvalidObstacles(String),
}

impl std::fmt::Display for ArenaError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArenaError::InvalidGeometry(why) => write!(f, "invalid arena geometry: {why}"),
            ArenaError::InvalidRewards(why) => write!(f, "invalid rewards: {why}"),
            ArenaError::InvalidBody(why) => write!(f, "invalid robot body: {why}"),
            ArenaError::InvalidObstacles(why) => write!(f, "invalid obstacles: {why}"),
        }
    }
}

impl std::error::Error for ArenaError {}
