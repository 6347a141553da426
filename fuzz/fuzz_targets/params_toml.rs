//! The parameter-file loader on arbitrary text: never panics; whatever
//! loads is valid and survives a write/read round trip unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sbw_core::params::Params;

fuzz_target!(|text: &str| {
    if let Ok(p) = Params::from_toml(text) {
        p.validate().expect("a loaded parameter set is valid");
        let back = Params::from_toml(&p.to_toml()).expect("its own TOML loads");
        assert_eq!(back, p);
    }
});
