<?xml version="1.0"?>
<package format="2">
  <name>locosoil</name>
  <version>0.1.0</version>
  <description>The locosoil quadruped-with-arm model (Wang, Adak, Fuentes, Table II).</description>
  <maintainer email="locosoil@example.org">locosoil</maintainer>
  <license>BSD-3-Clause</license>
</package>
