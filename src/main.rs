fn main() -> std::process::ExitCode {
    fcm::cli::main()
}
