//! naga's validation of generated WGSL and GLSL (wgpu's shader translator).

/// Parses and validates a WGSL module; panics with naga's message otherwise.
pub fn validate_wgsl(src: &str) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("WGSL parse: {}\n{src}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("WGSL validation: {e:?}\n{src}"));
}

/// The library inside a fragment shader whose `main` calls `calls` (GLSL needs a version and an
/// entry point; the generated library has neither, by design).
pub fn validate_glsl(lib: &str, calls: &str) {
    assert!(!lib.lines().any(|l| l.starts_with("#version")) && !lib.contains("void main("));
    let src = format!(
        "#version 450\n{lib}\nlayout(location = 0) out vec4 o_color;\nvoid main() {{\n    o_color = vec4({calls});\n}}\n"
    );
    let module = naga::front::glsl::Frontend::default()
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Fragment),
            &src,
        )
        .unwrap_or_else(|e| panic!("GLSL parse: {e:?}\n{src}"));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("GLSL validation: {e:?}\n{src}"));
}
