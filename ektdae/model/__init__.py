"""The model: parameters, the state layout, the regions' DAEs, the walls and the bed surface."""
