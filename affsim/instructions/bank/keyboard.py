"""Reasoning questions for Keyboard."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "press": (
        Q("I'm typing my password; which part of the keyboard do my fingertips push down?",
          "Entering a password, what part of the keyboard do I tap with my fingers?"),
        Q("To save my document with a shortcut, which part of the keyboard do I use?",
          "Which part of the keyboard do I hit for the Ctrl+S save command?"),
        Q("Playing a game, which part of the keyboard do I hammer to make my character run?",
          "In a video game, what part of the keyboard do my fingers strike to steer the player?"),
        Q("A robot must type a web address; which part of the keyboard should its finger poke?",
          "For a robot entering a URL, what part of the keyboard does its fingertip tap?"),
        Q("Which part of the keyboard makes the clicking sound when I write emails?",
          "When I'm writing an email, what part of the keyboard is clacking under my fingers?"),
        Q("The computer froze; which part of the keyboard do I push to restart with "
          "Ctrl+Alt+Delete?",
          "To force a restart with the three-finger salute, what part of the keyboard do I use?"),
        Q("My cat walked across the keyboard and typed gibberish; which part did her paws push?",
          "Which part of the keyboard got stepped on when the cat left random letters on screen?"),
        Q("Which part of this keyboard should I tap softly at night so I don't wake my roommate?",
          "To type quietly late at night, what part of the keyboard should I strike gently?"),
        Q("Learning to touch-type, which part of the keyboard do my fingers rest on and strike?",
          "Where do a touch typist's fingers hover and come down on the keyboard?"),
        Q("Which part of the keyboard do I push to enter a phone number into the spreadsheet?",
          "To punch digits into my spreadsheet, what part of the keyboard do I use?"),
    ),
}
