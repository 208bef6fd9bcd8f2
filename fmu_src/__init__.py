"""The controller's C sources (installed as vic.fmu_src: package data, compiled by
vic.controller.export). generated/ is written by `vic-run codegen`."""
