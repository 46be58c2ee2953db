"""The maze world in hardware (:mod:`hdl.world.maze_world`) and the closed loop of the
look-ahead core and the world (:mod:`hdl.world.closed_loop`)."""
