"""locosoil.models"""
