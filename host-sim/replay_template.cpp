// The page of replay.html, built from host-sim/replay/template.html with three.js inlined
// (CMake, at build time), embedded into the program: wbc_sim needs no file at run time.
#ifndef WBC_REPLAY_TEMPLATE
#error "WBC_REPLAY_TEMPLATE must name the built template (host-sim/CMakeLists.txt)"
#endif

__asm__(".pushsection .rodata\n"
        ".global wbc_replay_template_begin\n"
        ".global wbc_replay_template_end\n"
        "wbc_replay_template_begin:\n"
        ".incbin \"" WBC_REPLAY_TEMPLATE "\"\n"
        "wbc_replay_template_end:\n"
        ".byte 0\n"
        ".popsection\n");
