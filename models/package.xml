<?xml version="1.0"?>
<package format="2">
  <name>baxter_nash_models</name>
  <version>0.1.0</version>
  <description>Baxter left arm (from the manufacturer's figures) and the pick-and-place scene.</description>
  <maintainer email="baxter-nash@example.invalid">baxter-nash</maintainer>
  <license>BSD-3-Clause</license>
</package>
