//! Compiles gaitmap.proto with protox (pure Rust): no protoc binary is needed on any machine.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=gaitmap.proto");
    let descriptors = protox::compile(["gaitmap.proto"], ["."])?;
    tonic_prost_build::configure().compile_fds(descriptors)?;
    Ok(())
}
