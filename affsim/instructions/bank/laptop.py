"""Reasoning questions for Laptop."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "display": (
        Q("Sunlight is glaring off this laptop; which part should I tilt to see better?",
          "The window is reflecting on the laptop; what part do I angle to make things visible "
          "again?"),
        Q("Showing vacation photos to my grandma, which part of the laptop should face her?",
          "To let grandma see the holiday pictures, what part of the laptop do I turn toward her?"),
        Q("Which part of the laptop should I wipe with a soft cloth when fingerprints smudge the "
          "picture?",
          "Smudges are blurring what I see; which part of the laptop needs a gentle cleaning "
          "cloth?"),
        Q("During a video call, which part of the laptop shows my colleagues' faces?",
          "In an online meeting, where on the laptop do the other people appear?"),
        Q("Which part of this laptop should I dim at night to spare my eyes?",
          "To ease eye strain late in the evening, what part of the laptop do I make darker?"),
        Q("On a crowded train, which part of the laptop might strangers peek at to read my emails?",
          "Someone beside me could snoop on my messages; which part of the laptop would they "
          "glance at?"),
        Q("A robot checking whether the laptop has booted should point its camera at which part?",
          "To find out if the laptop is done starting up, which part should the robot observe?"),
        Q("The laptop still beeps but I can't see anything; which part is probably cracked?",
          "The laptop makes sounds but the picture is gone; what part might be broken?"),
        Q("Following a recipe on my laptop with floury hands, which part do I glance at for the "
          "steps?",
          "Cooking from an online recipe, what part of the laptop do I read the instructions "
          "from?"),
        Q("Where on the laptop do I read the low battery warning that just popped up?",
          "A battery alert appeared; which part of the laptop shows me the message?"),
    ),
    "press": (
        Q("I need to type an essay on this laptop; which part do my fingers hit?",
          "Writing a paper on the laptop, what part do my fingertips tap?"),
        Q("There is no mouse; which part of the laptop do I tap to click a link?",
          "Without a mouse, what part of the laptop can I touch to select a link?"),
        Q("Which part of the laptop do I push to mute the sound quickly during a meeting?",
          "To silence the laptop fast in a meeting, what part should my finger hit?"),
        Q("Crumbs are making some letters stick; which part of the laptop should I clean?",
          "Some letters won't register because of crumbs; what part of the laptop needs cleaning?"),
        Q("A robot must enter the login password on this laptop; which part does it tap?",
          "For a robot logging in to the laptop, what part should its fingertip tap?"),
        Q("Which part of the laptop do I swipe two fingers across to scroll a web page?",
          "Scrolling down a website, where on the laptop do I slide two fingers?"),
        Q("Filling in an online form on the laptop, which part do I use to enter my address?",
          "To put my home address into a web form, what part of the laptop do I use?"),
        Q("Which part of the laptop lights up from below so I can type in the dark?",
          "In a dark room, what glowing part of the laptop helps me find the letters?"),
        Q("To drag a file into a folder without a mouse, which part of the laptop do I hold down "
          "and slide on?",
          "Moving a file with no mouse attached, what part of the laptop do I click and drag "
          "across?"),
        Q("Which part of the laptop does my kid bang on when pretending to work like mom?",
          "Playing office, my child thumps away on which part of the laptop?"),
    ),
}
