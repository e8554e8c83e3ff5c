// Default options of the sanitizer runtimes, compiled into every executable
// of a DRC_SANITIZE build (CMakeLists.txt), so that `ctest --test-dir
// build-sanitize`, drcd and its worker processes behave the same without any
// environment. ASAN_OPTIONS, UBSAN_OPTIONS and LSAN_OPTIONS still override.

extern "C" {

// Every error is fatal and reported with a stack; exit code 1 like any
// failing test rather than ASan's 23.
__attribute__((used, visibility("default"))) const char* __asan_default_options() {
  return "halt_on_error=1:abort_on_error=0:exitcode=1:detect_stack_use_after_return=1:"
         "strict_string_checks=1:check_initialization_order=1:detect_leaks=1";
}

__attribute__((used, visibility("default"))) const char* __ubsan_default_options() {
  return "print_stacktrace=1:halt_on_error=1";
}

// LeakSanitizer stays on (detect_leaks=1 above): drcd (solving with Ipopt
// and MUMPS, serving DDS) exits from SIGTERM without a leak report and the
// fuzz targets report none, so nothing is suppressed. A leak of a Debian library drc does not build
// would be listed here as "leak:<library or function>\n", never one of drc's.
__attribute__((used, visibility("default"))) const char* __lsan_default_suppressions() {
  return "";
}

}  // extern "C"
