"""The shipped scenarios (installed as vic.scenarios: package data) and the demonstrations
they fit (demos/). `vic-run scenarios` lists them; vic.resources finds them by name."""
