//! Read fit records and write them back in the current format (`format`, `columns`, `data`
//! relative to the record's folder): `cargo run --example resave -- FIT.json [...]`.
//!
//! Reading and writing go through `FitRecord`, so a current record comes back byte for byte;
//! an older one is migrated (its values unchanged).

use normfit::prelude::*;
use std::path::Path;

fn main() -> Result<()> {
    for arg in std::env::args_os().skip(1) {
        let path = Path::new(&arg);
        let record = FitRecord::load(path)?;
        record.save(path)?;
        eprintln!("{}: format {}", path.display(), record.format);
    }
    Ok(())
}
