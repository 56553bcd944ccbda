//! The config loader on arbitrary text: a config it accepts must pass its own validation and
//! survive a round trip through `to_toml`.
#![no_main]

use bogieval::Config;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(cfg) = Config::from_toml_str(text, "fuzz.toml") {
        assert!(cfg.validate().is_ok());
        let again = Config::from_toml_str(&cfg.to_toml(), "round-trip.toml")
            .expect("a config's own TOML reads back");
        assert_eq!(again.to_toml(), cfg.to_toml());
    }
});
