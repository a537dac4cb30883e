//! Compiles `proto/dm_env_rpc.proto` with protox (no system `protoc`) and generates the tonic
//! service. `google/protobuf/any.proto` comes from protox's built-in well-known types and
//! `google/rpc/status.proto` from tonic-types' encoded descriptor set; the generated code uses
//! `prost_types::Any` and `tonic_types::Status` for them.

use prost::Message;
use protox::file::{
    ChainFileResolver, DescriptorSetFileResolver, GoogleFileResolver, IncludeFileResolver,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto/dm_env_rpc.proto");
    let mut status = prost_types::FileDescriptorSet::decode(tonic_types::pb::FILE_DESCRIPTOR_SET)?;
    // tonic-types compiled its protos from their own folder, so the file is named
    // "status.proto"; imports name it by its canonical path.
    for f in &mut status.file {
        if f.package() == "google.rpc" && f.name().ends_with("status.proto") {
            f.name = Some("google/rpc/status.proto".into());
        }
    }
    let mut resolver = ChainFileResolver::new();
    resolver.add(IncludeFileResolver::new("proto".into()));
    resolver.add(GoogleFileResolver::new());
    resolver.add(DescriptorSetFileResolver::new(status));
    let mut compiler = protox::Compiler::with_file_resolver(resolver);
    compiler.include_imports(true);
    compiler.open_file("dm_env_rpc.proto")?;
    let mut fds = compiler.file_descriptor_set();
    // Generate only our file; the imports map to the crates that ship them.
    fds.file.retain(|f| f.name() == "dm_env_rpc.proto");
    tonic_prost_build::configure()
        .build_client(false)
        .extern_path(".google.rpc.Status", "::tonic_types::Status")
        .extern_path(".google.protobuf.Any", "::prost_types::Any")
        .compile_fds(fds)?;
    Ok(())
}
