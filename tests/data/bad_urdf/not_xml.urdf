<?xml version="1.0"?>
<!-- not XML at all: a truncated element -->
<robot name="bad"><link name="base"
