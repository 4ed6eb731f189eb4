foreach(t cli scip-emulator grab-sweep manager calibrate register map novelty record experiments scene)
  add_subdirectory(${t})
endforeach()
