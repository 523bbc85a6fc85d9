xacktr_add_module(NAME core SHARED_FOR_VARIANTS DEPS Threads::Threads ${CMAKE_DL_LIBS})
