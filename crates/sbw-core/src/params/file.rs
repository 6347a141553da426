//! TOML files
